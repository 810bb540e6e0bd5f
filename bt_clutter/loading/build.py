"""Building the tree: each node from its registry entry, includes with their own
parameters and scope, every node's declared checks.

A node is a type name or a one-key mapping ``{type: body}``; the body holds its
parameters and, by the entry's arity, ``child`` or ``children``. Building a node
checks its parameters (:mod:`~bt_clutter.loading.parameters`), runs its kind's
``on_load`` hook (:mod:`~bt_clutter.loading.hooks`), checks the world
capabilities it ``requires`` (:mod:`~bt_clutter.loading.world`), then constructs
it. A node that cannot be built is None, and its subtree is still checked, so
every problem of the file shows at once.

    - include: {file: subtrees/horizon.yaml, params: {max_horizon: 3}, scope: h,
                remap: {horizon: /horizon}}
    - include: {tree: shelf_search, scope: search}   # a shipped tree, by name

Problems the including tree's wiring causes inside a subtree point at the include
in the root file (:class:`~bt_clutter.loading.state.IncludeSite`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import py_trees

from bt_clutter.context import Context
from bt_clutter.loading.bindings import primitives_section
from bt_clutter.loading.blackboard import subtree_blackboard
from bt_clutter.loading.hooks import NodeLoad
from bt_clutter.loading.parameters import check_params, substitute, tree_params
from bt_clutter.loading.source import read_file, scalar_str
from bt_clutter.loading.state import BAD, IncludeSite, LoadState, NodeInfo, key_node
from bt_clutter.loading.world import check_requires, included_world
from bt_clutter.nodes.base import resolve_keys
from bt_clutter.params import NodeRef, ParamError, describe
from bt_clutter.registry import Entry
from bt_clutter.shipped import shipped_tree, shipped_tree_names
from bt_clutter.yamlsrc import YList, YMap, YNode, YScalar, did_you_mean

Stack = tuple[Path, ...]  # the files being included, outermost first (cycle check)
INCLUDE_FIELDS = ("tree", "file", "params", "scope", "remap", "name")


def build_root(state: LoadState, doc: YMap, ctx: Context, path: Path,
               stack: Stack) -> py_trees.behaviour.Behaviour | None:
    root = doc.get("root")
    if root is None:
        return None
    return build(state, root, ctx, path, stack)


def build(state: LoadState, node: YNode, ctx: Context, path: Path,
          stack: Stack) -> py_trees.behaviour.Behaviour | None:
    """The behaviour ``node`` describes (None, with its problems reported)."""
    if isinstance(node, YScalar) and isinstance(node.value, str):
        type_node: YNode = node
        type_name, body = node.value, None
    elif isinstance(node, YMap) and len(node) == 1:
        type_name, body = next(iter(node.items()))
        type_node = node.key_node(type_name)
    elif isinstance(node, YMap):
        keys = ", ".join(k for k, _ in node.items()) or "none"
        state.problems.append(node.problem(
            f"a node is a mapping with exactly one key, its type (e.g. 'sequence:'); got keys: {keys}"))
        return None
    else:
        state.problems.append(node.problem(f"expected a node (a type name or a one-key mapping), got {node.kind}"))
        return None
    if type_name == "include":
        return include(state, type_node, body, ctx, path, stack)
    entry = state.lookup("node", type_name, type_node)
    if entry is None:
        scan_children(state, body, ctx, path, stack)
        return None
    return build_entry(state, entry, type_node, body, ctx, path, stack)


def scan_children(state: LoadState, body: YNode | None, ctx: Context, path: Path,
                  stack: Stack) -> None:
    """Check the subtrees under a node that could not be built, so all errors show."""
    if isinstance(body, YList):
        for child in body:
            build(state, child, ctx, path, stack)
    elif isinstance(body, YMap):
        for key in ("children", "child", "condition"):
            if key in body:
                scan_children(state, body[key] if key == "children" else
                              YList(body.file, body.line, body.col, [body[key]]),
                              ctx, path, stack)


def _children(state: LoadState, entry: Entry, what: str, at: YNode, mapping: YMap | None,
              values: dict[str, YNode], children_node: YNode | None, ctx: Context,
              path: Path, stack: Stack) -> dict[str, Any]:
    """The ``child`` or ``children`` keyword arguments, by the entry's arity (a child
    that could not be built is None)."""
    kwargs: dict[str, Any] = {}
    child_keys: tuple[str, ...] = getattr(entry.target, "child_keys", ())
    if entry.arity == "composite" and child_keys:
        children: list[Any] = []
        for key in child_keys:
            cnode = values.pop(key, None)
            if cnode is None:
                state.problems.append(at.problem(f"{what} needs '{key}': a node"))
                children.append(None)
                continue
            children.append(build(state, cnode, ctx, path, stack))
        kwargs["children"] = children
    elif entry.arity == "composite":
        children_node = children_node if children_node is not None else values.pop("children", None)
        if not isinstance(children_node, YList) or len(children_node) == 0:
            empty = children_node if isinstance(children_node, YList | YMap) else at
            state.problems.append(empty.problem(
                f"{what} needs at least one child (a non-empty 'children' list)"))
            kwargs["children"] = []
        else:
            kwargs["children"] = [build(state, c, ctx, path, stack) for c in children_node]
    elif entry.arity == "decorator":
        cnode = values.pop("child", None)
        wrong = values.pop("children", None)
        kwargs["child"] = None
        if wrong is not None:
            state.problems.append(key_node(mapping or at, "children").problem(
                f"{what} is a decorator: it takes exactly one 'child', not 'children'"))
            scan_children(state, wrong, ctx, path, stack)
        elif cnode is None:
            state.problems.append(at.problem(f"{what} is a decorator: it needs exactly one 'child'"))
        elif isinstance(cnode, YList):
            state.problems.append(cnode.problem(
                f"{what} is a decorator: 'child' must be one node, not a list"))
        else:
            kwargs["child"] = build(state, cnode, ctx, path, stack)
    else:
        for key in ("children", "child"):
            if key in values:
                state.problems.append(key_node(mapping or at, key).problem(
                    f"{what} is a leaf: it takes no '{key}'"))
                values.pop(key)
    return kwargs


def _on_load(state: LoadState, entry: Entry, params: dict[str, Any], at: YNode,
             whole: YNode, what: str) -> None:
    """The node kind's own load hook; one that raises is a problem at the node."""
    if entry.on_load is None:
        return
    try:
        entry.on_load(NodeLoad(entry, params, at, whole, state))
    except Exception as exc:  # a broken hook must not show a traceback
        state.problems.append(whole.problem(
            f"{what}: its load check raised {type(exc).__name__}: {exc}"))


def build_entry(state: LoadState, entry: Entry, type_node: YNode, body: YNode | None,
                ctx: Context, path: Path, stack: Stack) -> Any:
    """Build a node of a registered type from its body."""
    what = f"node {entry.name!r}"
    values: dict[str, YNode] = {}
    at: YNode = type_node  # where problems about the whole node point: its key
    children_node: YNode | None = None
    child_keys: tuple[str, ...] = getattr(entry.target, "child_keys", ())
    if body is None or (isinstance(body, YScalar) and body.value is None):
        pass
    elif isinstance(body, YList) and entry.arity == "composite" and not child_keys:
        children_node = body
    elif isinstance(body, YMap):
        values = dict(body.items())
    else:
        expected = ("a list of children or a mapping with 'children'"
                    if entry.arity == "composite" else "a mapping of parameters")
        state.problems.append(body.problem(f"{what}: expected {expected}, got {body.kind}"))
        return None
    mapping = body if isinstance(body, YMap) else None
    name_node = values.pop("name", None)
    name = entry.name
    if name_node is not None:
        named = substitute(state, name_node, ctx.params)
        if named is not BAD:
            if isinstance(named, str) and named:
                name = named
            else:
                state.problems.append(name_node.problem(
                    f"'name' must be a string, got {describe(named)}"))
    kwargs = _children(state, entry, what, at, mapping, values, children_node, ctx, path, stack)
    # node-valued params (e.g. eternal_guard's condition)
    node_params = {k for k, p in entry.params.items() if p.type is NodeRef}
    for key in node_params:
        if key in values:
            kwargs[key] = build(state, values.pop(key), ctx, path, stack)
        elif entry.params[key].required:
            state.problems.append(at.problem(f"{what} needs '{key}': a node"))
            kwargs[key] = None
    before = len(state.problems)
    params = check_params(state, {k: p for k, p in entry.params.items() if k not in node_params},
                          values, mapping or at, what, ctx.params,
                          open_params=entry.open_params, whole=at)
    _on_load(state, entry, params, mapping or at, at, what)
    check_requires(state, entry.requires, at, what)
    own_problems = len(state.problems) > before
    children = [c.name for c in kwargs.get("children", []) if c is not None]
    writes = [ctx.key(k) for k in resolve_keys(entry.writes, params, children)]
    if own_problems or any(v is None for k, v in kwargs.items() if k in ("child", *node_params)) \
            or any(c is None for c in kwargs.get("children", [])):
        # Keep what the node would have written, so one mistake does not also
        # report "nothing writes it" for every key it provides.
        state.rejected_writes.update(writes)
        return None
    naming = getattr(entry.target, "display_name", None)
    if name_node is None and callable(naming):
        name = naming({k: params[k] for k in values if k in params})  # as written
    try:
        behaviour = entry.target(name=name, ctx=ctx, **kwargs, **params)
    except ParamError as exc:  # a builder rejecting one of its params
        where = values.get(exc.param)
        if exc.index is not None and isinstance(where, YList) and exc.index < len(where):
            where = where.items[exc.index]
        state.problems.append((where or at).problem(f"{what}: parameter {exc.param!r}: {exc}"))
        state.rejected_writes.update(writes)
        return None
    except Exception as exc:  # a node constructor rejecting its params
        state.problems.append(at.problem(f"{what} could not be built: {exc}"))
        state.rejected_writes.update(writes)
        return None
    required = tuple(k for k in entry.reads if not k.endswith("?"))
    reads = [ctx.key(k) for k in resolve_keys(required, params)]
    shown = dict(params) if entry.arity == "decorator" or entry.name == "repeat_until" else \
        {k: params[k] for k in values if k in params}
    state.info[id(behaviour)] = NodeInfo(entry.name, type_node.file, type_node.line,
                                         type_node.col, reads, writes, params=shown)
    if state.includes:
        state.sites[id(behaviour)] = state.includes[0]
    return behaviour


def include_path(state: LoadState, body: YMap, ctx: Context, path: Path) -> Path | None:
    """The file an include names: ``tree: NAME`` (a shipped tree or subtree, as
    ``bt-clutter run NAME`` finds it) or ``file: PATH`` (relative to the including
    file); exactly one of the two."""
    given = [key for key in ("tree", "file") if key in body]
    if len(given) != 1:
        at = body.key_node("file") if len(given) == 2 else body
        state.problems.append(at.problem(
            "include needs exactly one of 'tree' (a shipped tree's name, e.g. "
            "{tree: shelf_search}) and 'file' (a path relative to this file)"
            + (", not both" if given else "")))
        return None
    key = given[0]
    value = substitute(state, body[key], ctx.params)
    if value is BAD:
        return None
    if not isinstance(value, str) or not value:
        what = "a shipped tree's name" if key == "tree" else "a path string"
        state.problems.append(body[key].problem(
            f"include '{key}' must be {what}, got {describe(value)}"))
        return None
    if key == "file":
        sub_path = path.parent / value
        if not sub_path.is_file():
            stem = Path(value).stem
            hint = (f"; the shipped tree {stem!r} is included with 'tree: {stem}'"
                    if stem in shipped_tree_names() else "")
            state.problems.append(body["file"].problem(
                f"included file not found: {sub_path}{hint}"))
            return None
        return sub_path
    if "/" in value or value.endswith((".yaml", ".yml")):
        state.problems.append(body["tree"].problem(
            f"include 'tree' takes a shipped tree's name (e.g. shelf_search), not a path: "
            f"use 'file: {value}' for a file"))
        return None
    try:
        return shipped_tree(value)
    except FileNotFoundError as exc:
        state.problems.append(body["tree"].problem(f"include: {exc}"))
        return None


def include(state: LoadState, type_node: YNode, body: YNode | None, ctx: Context, path: Path,
            stack: Stack) -> Any:
    """An included subtree: its file, parameters, scope and remaps (cycles are an error)."""
    if not isinstance(body, YMap):
        state.problems.append((body or type_node).problem(
            "include needs a mapping with 'tree' (a shipped tree's name) or 'file' (and "
            "optionally params, scope, remap, name)"))
        return None
    for key in body.entries:
        if key not in INCLUDE_FIELDS:
            state.problems.append(body.key_node(key).problem(
                f"include has no field {key!r}{did_you_mean(key, INCLUDE_FIELDS)}"))
    sub_path = include_path(state, body, ctx, path)
    if sub_path is None:
        return None
    source = body["tree"] if "tree" in body else body["file"]
    resolved = sub_path.resolve()
    if resolved in stack:
        chain = " -> ".join(p.name for p in (*stack, resolved))
        state.problems.append(source.problem(f"include cycle: {chain}"))
        return None
    doc = read_file(state, sub_path)
    if doc is None:
        return None
    overrides = {}
    pnode = body.get("params")
    if isinstance(pnode, YMap):
        overrides = {k: substitute(state, v, ctx.params) for k, v in pnode.items()}
    elif pnode is not None:
        state.problems.append(pnode.problem("include 'params' must be a mapping"))
    sub_params = tree_params(state, doc, sub_path, overrides, top=False, at=pnode or body)
    scope_node = body.get("scope")
    scope_name = sub_path.stem
    if scope_node is not None:
        scope_name = scalar_str(state, scope_node, "include 'scope'") or scope_name
    remap: dict[str, str] = {}
    rnode = body.get("remap")
    if isinstance(rnode, YMap):
        for key, target in rnode.items():
            tname = scalar_str(state, target, f"remap target of {key!r}")
            if tname:
                remap[key] = ctx.key(tname)
    elif rnode is not None:
        state.problems.append(rnode.problem("include 'remap' must be a mapping of key: parent_key"))
    sub_ctx = ctx.child(f"{ctx.scope}{scope_name}/", sub_params, remap)
    sub_name = str(body["tree"].plain()) if "tree" in body else sub_path.name
    top = not state.includes  # an include written in the root file
    if top:
        state.includes.append(IncludeSite(type_node, sub_name, sub_ctx.scope, remap))
    world = state.world
    try:
        if not included_world(state, doc, sub_params, state.includes[0].node, sub_name):
            state.world = None  # one problem at the include, not one per node of the subtree
        primitives_section(state, doc, sub_params, override=False)
        subtree_blackboard(state, doc, sub_ctx, sub_params, type_node, sub_path.name)
        built = build_root(state, doc, sub_ctx, sub_path, (*stack, resolved))
    finally:
        state.world = world
        if top:
            state.includes.pop()
    if built is not None and "name" in body:
        built.name = scalar_str(state, body["name"], "'name'") or built.name
    return built
