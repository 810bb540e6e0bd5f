"""Load a YAML tree file into a py_trees tree, validating everything first.

The file format is documented in ``docs/tree-format.md``. Loading is one pass
that builds the tree and collects every problem it meets (unknown node types
with a "did you mean", bad parameters, missing children, unbound primitive
slots, blackboard keys nobody writes, include cycles), then raises one
:class:`~bt_clutter.yamlsrc.SourceFileError` listing them all with positions.
Nothing is ticked and no world is needed to load, so ``bt-clutter validate``
and ``bt-clutter run`` check exactly the same things.

    loaded = load_tree("trees/explore.yaml")
    loaded.root          # a py_trees behaviour
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees

from bt_clutter.context import Context, RunState
from bt_clutter.contracts import is_primitive_class
from bt_clutter.nodes.base import resolve_keys
from bt_clutter.params import REQUIRED, NodeRef, Param, ParamError, declared_param, describe
from bt_clutter.registry import KIND_NAMES, Entry, Registry, import_target
from bt_clutter.shipped import tree_path
from bt_clutter.yamlsrc import (
    Problem,
    SourceFileError,
    YList,
    YMap,
    YNode,
    YScalar,
    did_you_mean,
    load_yaml_file,
)

_BAD = object()  # a value already reported as a problem

TOP_LEVEL_KEYS = ("tree", "doc", "world", "primitives", "params", "blackboard", "inputs", "root")
COMMAND_LINE = "<command line>"  # where --param / --primitive / --world-param problems point
# Keys that give away a file of another kind (docs/scene-format.md, docs/grid-format.md).
OTHER_FILE_KINDS = {"scene": ("bricks", "generate"), "grid": ("rows", "cols", "layout")}


def file_kind(doc: YNode) -> str | None:
    """``"tree"``, ``"scene"`` or ``"grid"`` by a file's top-level keys (None: unclear)."""
    if not isinstance(doc, YMap):
        return None
    if "root" in doc:
        return "tree"
    for kind, markers in OTHER_FILE_KINDS.items():
        if any(key in doc for key in markers):
            return kind
    return None


@dataclass
class NodeInfo:
    """Where a built behaviour came from, for errors, rendering and recording."""

    type: str
    file: str
    line: int
    col: int
    reads: list[str] = field(default_factory=list)  # absolute keys
    writes: list[str] = field(default_factory=list)
    path: str = ""  # unique, readable: "root/one round/pick isolated bricks"


@dataclass
class LoadedTree:
    path: Path
    name: str
    doc: str
    root: py_trees.behaviour.Behaviour
    ctx: Context
    world_type: str | None
    world_params: dict[str, Any]
    params: dict[str, Any]
    bindings: dict[str, str]  # slot -> implementation spec
    blackboard: dict[str, Any]  # absolute key -> initial value
    info: dict[int, NodeInfo]  # id(behaviour) -> info
    paths: dict[int, str] = field(default_factory=dict)  # id(behaviour) -> unique path

    def seed_blackboard(self) -> None:
        """Write the tree's initial ``blackboard:`` values (the runner does this first)."""
        for key, value in self.blackboard.items():
            py_trees.blackboard.Blackboard.set(key, value)

    @property
    def node_count(self) -> int:
        return sum(1 for _ in self.root.iterate())


def _key_node(node: YNode, key: str) -> YNode:
    """Where ``key`` is written in a mapping (the mapping itself otherwise)."""
    return node.key_node(key) if isinstance(node, YMap) else node


def _cli_node(text: str = "") -> YScalar:
    return YScalar(COMMAND_LINE, 1, 1, text)


def unique_paths(root: py_trees.behaviour.Behaviour) -> dict[int, str]:
    """A unique, readable path per node: names from the root joined by ``/``, with a
    ``[k]`` suffix where siblings share a name (``one round/sequence[2]/spread``)."""
    def clean(name: str) -> str:
        return " ".join(str(name).split())

    paths = {id(root): clean(root.name)}
    stack = [root]
    while stack:
        node = stack.pop()
        children = list(getattr(node, "children", []))
        names = [clean(c.name) for c in children]
        seen: dict[str, int] = {}
        for child, name in zip(children, names, strict=True):
            seen[name] = seen.get(name, 0) + 1
            label = f"{name}[{seen[name]}]" if names.count(name) > 1 else name
            paths[id(child)] = f"{paths[id(node)]}/{label}"
            stack.append(child)
    return paths


class _Loader:
    def __init__(self, ctx: Context, param_overrides: Mapping[str, Any],
                 primitive_overrides: Mapping[str, str],
                 world_overrides: Mapping[str, Any], world: str | None = None) -> None:
        self.ctx = ctx
        self.world_override = world  # --world: another world type for the tree
        self.world_slots: dict[str, str] | None = None  # its default slots, when rebound
        self.registry: Registry = ctx.run.registry
        self.param_overrides = dict(param_overrides)
        self.primitive_overrides = dict(primitive_overrides)
        self.world_overrides = dict(world_overrides)
        self.problems: list[Problem] = []
        self.info: dict[int, NodeInfo] = {}
        self.bindings: dict[str, str] = {}
        self.binding_nodes: dict[str, YNode] = {}
        self.primitive_classes: dict[str, type] = {}
        self.attempted: set[str] = set()  # slots with a binding (valid or reported)
        self.declared_slots: set[str] = set()  # slots named in any primitives: section
        self.used_slots: list[tuple[str, YNode]] = []
        self.provided: set[str] = set()  # absolute keys given from outside
        self.rejected_writes: set[str] = set()  # declared writes of nodes that were rejected
        # (absolute key, include node, subtree file, input name): a subtree's inputs,
        # which the including tree must provide.
        self.include_inputs: list[tuple[str, YNode, str, str]] = []
        self.blackboard: dict[str, Any] = {}

    def lookup(self, kind: str, name: str, node: YNode, hint: str = "") -> Entry | None:
        """The registry entry, or None with a problem that says why it is unavailable."""
        entry = self.registry.get(kind, name)
        if entry is not None:
            return entry
        names = self.registry.names(kind)
        if self.registry.is_claimed(kind, name):
            self.problems.append(node.problem(
                f"{KIND_NAMES[kind]} {name!r} is unavailable: {self.registry.problem(kind, name)}"))
            return None
        message = f"unknown {KIND_NAMES[kind]} {name!r}{did_you_mean(name, names)}{hint}"
        broken = self.registry.problem(kind, name)
        if broken:
            message += f" (note: {broken})"
        self.problems.append(node.problem(message))
        return None

    # ---------------------------------------------------------------- files
    def read_file(self, path: Path) -> YMap | None:
        try:
            doc = load_yaml_file(path)
        except SourceFileError as exc:
            self.problems.extend(exc.problems)
            return None
        if not isinstance(doc, YMap):
            self.problems.append(doc.problem(f"expected a tree file (a mapping with {', '.join(TOP_LEVEL_KEYS)}), got {doc.kind}"))
            return None
        kind = file_kind(doc)
        if kind in OTHER_FILE_KINDS:
            self.problems.append(doc.problem(
                f"this is a {kind} file, not a tree file: give it to a tree's world with "
                f"`bt-clutter run TREE --scene {path.name}` (`bt-clutter validate` checks it "
                f"by the {kind} file rules)"))
            return None
        for key, _node in doc.items():
            if key not in TOP_LEVEL_KEYS:
                self.problems.append(doc.key_node(key).problem(
                    f"unknown top-level key {key!r}{did_you_mean(key, TOP_LEVEL_KEYS)}; "
                    f"expected one of {', '.join(TOP_LEVEL_KEYS)}"))
        if "root" not in doc:
            self.problems.append(doc.problem("missing 'root': the tree's root node"))
        return doc

    def mapping(self, doc: YMap, key: str) -> YMap | None:
        node = doc.get(key)
        if node is None or (isinstance(node, YScalar) and node.value is None):
            return None
        if not isinstance(node, YMap):
            self.problems.append(node.problem(f"'{key}' must be a mapping, got {node.kind}"))
            return None
        return node

    def scalar_str(self, node: YNode, what: str) -> str | None:
        if isinstance(node, YScalar) and isinstance(node.value, str) and node.value:
            return node.value
        self.problems.append(node.problem(f"{what} must be a string, got {describe(node.plain())}"))
        return None

    # ------------------------------------------------------------ top level
    def load_root_file(self, path: Path) -> dict[str, Any]:
        doc = self.read_file(path)
        if doc is None:
            raise SourceFileError(self.problems)
        name = doc.get("tree")
        tree_name = path.stem
        if name is not None:
            tree_name = self.scalar_str(name, "'tree' (the tree's name)") or tree_name
        doc_node = doc.get("doc")
        doc_text = str(doc_node.plain()) if doc_node is not None and doc_node.plain() else ""

        params = self.tree_params(doc, path, self.param_overrides, top=True)
        ctx = self.ctx.child("/", params, {})
        world_type, world_params = self.world_section(doc, params)
        self.primitives_section(doc, params, override=True)
        self.blackboard_section(doc, ctx, params)
        root = self.build_root(doc, ctx, path, (path.resolve(),))
        self.check_slots()
        self.check_blackboard()
        if self.problems or root is None:
            raise SourceFileError(self.problems or [doc.problem("the tree could not be built")])
        return {"name": tree_name, "doc": doc_text, "root": root, "world_type": world_type,
                "world_params": world_params, "params": params, "ctx": ctx}

    def tree_params(self, doc: YMap, path: Path, overrides: Mapping[str, Any],
                    top: bool, at: YNode | None = None) -> dict[str, Any]:
        """The file's parameters with ``overrides`` applied, each typed by its declaration."""
        section = self.mapping(doc, "params")
        params: dict[str, Any] = {}
        specs: dict[str, Param] = {}
        for key, node in section.items() if section is not None else ():
            declared = declared_param(node.plain())
            if isinstance(declared, str):
                self.problems.append(node.problem(f"parameter {key!r}: {declared}"))
                continue
            params[key], specs[key] = declared
        for key, value in overrides.items():
            where = at or doc
            if top:
                where = _cli_node()
            if key not in params:
                self.problems.append(where.problem(
                    (f"--param {key}: " if top else "")
                    + f"{path.name} has no parameter {key!r}{did_you_mean(key, params)}"
                    + (f"; it takes {', '.join(params)}" if params else "; it takes none")))
                continue
            spec = specs[key]
            if spec.type is str and isinstance(value, int | float) and not isinstance(value, bool):
                value = str(value)  # command-line text that happened to look like a number
            error = spec.check(value)
            if error:
                self.problems.append(where.problem(
                    (f"--param {key}: " if top else "") + f"{path.name}: parameter {key!r} {error}"
                    + (f" (declared {spec.type_name()} by its default {spec.default!r})"
                       if "expected" in error and spec.default is not None else "")))
                continue
            params[key] = value
        return params

    def world_section(self, doc: YMap, params: Mapping[str, Any]) -> tuple[str | None, dict[str, Any]]:
        node = doc.get("world")
        if self.world_override is not None:
            tree_type = None
            if isinstance(node, YScalar):
                tree_type = node.value
            elif isinstance(node, YMap):
                type_node = node.get("type")
                tree_type = type_node.value if isinstance(type_node, YScalar) else None
            if tree_type != self.world_override:
                return self.rebound_world(self.world_override, tree_type)
        if node is None:
            if self.world_overrides:
                self.problems.append(_cli_node().problem(
                    "--world-param: the tree names no world (add 'world: {type: ...}')"))
            return None, {}
        node_type: YNode
        if isinstance(node, YScalar):
            node_type, body = node, YMap(node.file, node.line, node.col)
        elif isinstance(node, YMap) and "type" in node:
            node_type, body = node["type"], node
        else:
            self.problems.append(node.problem("'world' must be a world type name or a mapping "
                                              "with 'type' and its parameters"))
            return None, {}
        type_name = self.scalar_str(node_type, "world type")
        if type_name is None:
            return None, {}
        entry = self.lookup("world", type_name, node_type)
        if entry is None:
            return None, {}
        values = {k: v for k, v in body.items() if k != "type"}
        what = f"world {type_name!r}"
        before = len(self.problems)
        checked = self.check_params(entry.params, values, body, what, params,
                                    fill_defaults=False, whole=node_type)
        checked.update(self._command_line_world_params(entry, what, self.world_overrides,
                                                       _cli_node()))
        if len(self.problems) == before:
            for message in self._world_constraints(entry, checked):
                self.problems.append(node_type.problem(f"{what}: {message}"))
        return type_name, checked

    def _command_line_world_params(self, entry: Entry, what: str, values: dict[str, Any],
                                   cli: YNode) -> dict[str, Any]:
        """The world parameters given on the command line (or a world's rebind
        defaults), each checked against the world's declared parameters."""
        checked: dict[str, Any] = {}
        for key, value in values.items():
            if key not in entry.params:
                known = ", ".join(entry.params) or "none"
                self.problems.append(cli.problem(
                    f"--world-param {key}: {what} has no parameter {key!r}"
                    f"{did_you_mean(key, entry.params)}; its parameters: {known}"))
                continue
            error = entry.params[key].check(value)
            if error:
                self.problems.append(cli.problem(f"--world-param {key}: {what}: parameter "
                                                 f"{key!r} {error}"))
                continue
            checked[key] = value
        return checked

    @staticmethod
    def _world_constraints(entry: Entry, checked: dict[str, Any]) -> list[str]:
        """Constraints between a world's parameters (e.g. objects <= rows x cols),
        checked at load time so that `validate` catches what the world's constructor
        would raise."""
        check = getattr(entry.target, "check_params", None)
        if not callable(check):
            return []
        merged = {k: p.default for k, p in entry.params.items() if not p.required}
        merged.update(checked)
        return list(check(merged) or ())

    def rebound_world(self, type_name: str, tree_type: Any) -> tuple[str | None, dict[str, Any]]:
        """``--world TYPE`` replacing the tree's world: the world starts from its own
        ``rebind_params`` (then ``--world-param``), and the tree's slots get its default
        bindings (``--primitive`` still wins)."""
        cli = _cli_node(type_name)
        entry = self.lookup("world", type_name, cli, "" if tree_type is None else
                            f" (--world replaces the tree's world {tree_type!r})")
        if entry is None:
            return None, {}
        what = f"world {type_name!r}"
        self.world_slots = dict(entry.slots)
        values = dict(entry.rebind_params)
        values.update(self.world_overrides)
        before = len(self.problems)
        checked = self._command_line_world_params(entry, what, values, cli)
        if len(self.problems) == before:
            for message in self._world_constraints(entry, checked):
                self.problems.append(cli.problem(f"--world {type_name}: {what}: {message}"))
        return type_name, checked

    def world_binding(self, slot: str, node: YNode) -> tuple[str | None, YNode]:
        """The binding of a tree's slot once ``--world`` rebound the tree: the new
        world's default (a problem at the slot's binding when it has none)."""
        assert self.world_slots is not None
        spec = self.world_slots.get(slot)
        if spec is None:
            known = ", ".join(f"{k}={v}" for k, v in self.world_slots.items()) or "none"
            self.problems.append(node.problem(
                f"slot {slot!r}: world {self.world_override!r} (--world) has no default "
                f"binding for it{did_you_mean(slot, self.world_slots)}; its defaults: {known}; "
                f"bind it with --primitive {slot}=IMPLEMENTATION"))
        return spec, node

    def primitives_section(self, doc: YMap, params: Mapping[str, Any], override: bool) -> None:
        section = self.mapping(doc, "primitives")
        items: list[tuple[str, str | None, YNode]] = []
        if section is not None:
            for slot, node in section.items():
                self.declared_slots.add(slot)
                if override and slot in self.primitive_overrides:
                    continue  # the command line rebinds this slot
                if self.world_slots is not None and slot not in self.primitive_overrides:
                    if slot not in self.attempted:
                        items.append((slot, *self.world_binding(slot, node)))
                    continue
                items.append((slot, self.scalar_str(node, f"implementation of slot {slot!r}"), node))
        if override:
            for slot, override_spec in self.primitive_overrides.items():
                node = _cli_node(override_spec)
                if not slot or not override_spec:
                    self.problems.append(node.problem(
                        f"--primitive {slot}={override_spec}: expected SLOT=IMPLEMENTATION "
                        "(e.g. spread=panda.spread)"))
                    continue
                items.append((slot, override_spec, node))
        for slot, spec, node in items:
            if spec is None:
                self.attempted.add(slot)  # reported already
                continue
            if not override and slot in self.attempted:
                continue
            self.attempted.add(slot)
            cls = self.resolve_primitive(spec, node)
            if cls is not None:
                self.bindings[slot] = spec
                self.binding_nodes[slot] = node
                self.primitive_classes[slot] = cls

    def resolve_primitive(self, spec: str, node: YNode) -> type | None:
        if ":" in spec:
            try:
                target = import_target(spec)
            except (ImportError, AttributeError) as exc:
                self.problems.append(node.problem(f"cannot import primitive {spec!r}: {exc}"))
                return None
            except SyntaxError as exc:
                where = f"{exc.filename}:{exc.lineno}:{exc.offset or 1}" if exc.filename else ""
                self.problems.append(node.problem(
                    f"cannot import primitive {spec!r}: syntax error in its module"
                    + (f" at {where}" if where else "") + f": {exc.msg}"))
                return None
            except Exception as exc:  # the module raised while being imported
                self.problems.append(node.problem(
                    f"cannot import primitive {spec!r}: importing its module raised "
                    f"{type(exc).__name__}: {exc}"))
                return None
        else:
            entry = self.lookup("primitive", spec, node,
                                "; use a registered name (see `bt-clutter nodes`) or "
                                "'package.module:Class'")
            if entry is None:
                return None
            target = entry.target
        if not is_primitive_class(target):
            self.problems.append(node.problem(
                f"{spec!r} is not a primitive: expected a class with plan() and execute()"))
            return None
        return target

    def blackboard_section(self, doc: YMap, ctx: Context, params: Mapping[str, Any]) -> None:
        section = self.mapping(doc, "blackboard")
        if section is not None:
            for key, node in section.items():
                value = self.substitute(node, params)
                self.blackboard[ctx.key(key)] = value
                self.provided.add(ctx.key(key))
        for input_key in self.inputs(doc):
            self.provided.add(ctx.key(input_key))

    def inputs(self, doc: YMap) -> list[str]:
        """The keys a file's ``inputs:`` lists."""
        node = doc.get("inputs")
        if node is None:
            return []
        if not isinstance(node, YList):
            self.problems.append(node.problem("'inputs' must be a list of blackboard keys"))
            return []
        keys = [self.scalar_str(item, "an input key") for item in node]
        return [k for k in keys if k]

    def build_root(self, doc: YMap, ctx: Context, path: Path,
                   stack: tuple[Path, ...]) -> py_trees.behaviour.Behaviour | None:
        root = doc.get("root")
        if root is None:
            return None
        return self.build(root, ctx, path, stack)

    # ---------------------------------------------------------------- nodes
    def substitute(self, node: YNode, params: Mapping[str, Any]) -> Any:
        """Plain value of ``node`` with ``$name`` strings replaced by parameters."""
        if isinstance(node, YScalar):
            value = node.value
            if isinstance(value, str) and value.startswith("$") and len(value) > 1:
                name = value[1:]
                if name in params:
                    return params[name]
                self.problems.append(node.problem(
                    f"unknown parameter {value!r}{did_you_mean(name, params)}"
                    + (f"; the tree's params are {', '.join(params)}" if params else
                       "; the tree has no params section")))
                return _BAD
            return value
        if isinstance(node, YList):
            return [self.substitute(i, params) for i in node]
        if isinstance(node, YMap):
            return {k: self.substitute(v, params) for k, v in node.items()}
        return None

    def check_params(self, specs: Mapping[str, Param], values: Mapping[str, YNode], at: YNode,
                     what: str, params: Mapping[str, Any], open_params: bool = False,
                     fill_defaults: bool = True, whole: YNode | None = None) -> dict[str, Any]:
        """Check ``values`` against ``specs``; problems about one value point at it,
        problems about the whole node (a missing parameter) at ``whole``."""
        result: dict[str, Any] = {}
        whole = whole or at
        for key, vnode in values.items():
            if key not in specs:
                if open_params:
                    result[key] = self.substitute(vnode, params)
                    continue
                known = ", ".join(specs) if specs else "none"
                knode = at.key_node(key) if isinstance(at, YMap) else vnode
                self.problems.append(knode.problem(
                    f"{what} has no parameter {key!r}{did_you_mean(key, specs)}; its parameters: {known}"))
                continue
            value = self.substitute(vnode, params)
            if value is _BAD:
                continue
            error = specs[key].check(value)
            if error:
                self.problems.append(vnode.problem(f"{what}: parameter {key!r} {error}"))
                continue
            if isinstance(value, list) and not self.check_items(specs[key], key, value, vnode, what):
                continue
            result[key] = value
        for key, spec in specs.items():
            if key in result or key in values:
                continue
            if spec.required:
                self.problems.append(whole.problem(
                    f"{what} needs parameter {key!r} ({spec.type_name()}"
                    + (f": {spec.doc}" if spec.doc else "") + ")"))
            elif fill_defaults:
                result[key] = spec.default
        return result

    def check_items(self, spec: Param, key: str, value: list, vnode: YNode, what: str) -> bool:
        """Check each element of a list parameter, pointing at the bad one."""
        ok = True
        for index, item in enumerate(value):
            error = spec.check_item(item)
            if error:
                where = vnode.items[index] if isinstance(vnode, YList) and index < len(vnode) else vnode
                self.problems.append(where.problem(f"{what}: {key}[{index}] {error}"))
                ok = False
        return ok

    def build(self, node: YNode, ctx: Context, path: Path,
              stack: tuple[Path, ...]) -> py_trees.behaviour.Behaviour | None:
        if isinstance(node, YScalar) and isinstance(node.value, str):
            type_node: YNode = node
            type_name, body = node.value, None
        elif isinstance(node, YMap) and len(node) == 1:
            type_name, body = next(iter(node.items()))
            type_node = node.key_node(type_name)
        elif isinstance(node, YMap):
            keys = ", ".join(k for k, _ in node.items()) or "none"
            self.problems.append(node.problem(
                f"a node is a mapping with exactly one key, its type (e.g. 'sequence:'); got keys: {keys}"))
            return None
        else:
            self.problems.append(node.problem(f"expected a node (a type name or a one-key mapping), got {node.kind}"))
            return None
        if type_name == "include":
            return self.include(type_node, body, ctx, path, stack)
        entry = self.lookup("node", type_name, type_node)
        if entry is None:
            self.scan_children(body, ctx, path, stack)
            return None
        return self.build_entry(entry, type_node, body, ctx, path, stack)

    def scan_children(self, body: YNode | None, ctx: Context, path: Path,
                      stack: tuple[Path, ...]) -> None:
        """Check the subtrees under a node that could not be built, so all errors show."""
        if isinstance(body, YList):
            for child in body:
                self.build(child, ctx, path, stack)
        elif isinstance(body, YMap):
            for key in ("children", "child", "condition"):
                if key in body:
                    self.scan_children(body[key] if key == "children" else
                                       YList(body.file, body.line, body.col, [body[key]]),
                                       ctx, path, stack)

    def build_entry(self, entry: Entry, type_node: YNode, body: YNode | None,
                    ctx: Context, path: Path, stack: tuple[Path, ...]) -> Any:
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
            self.problems.append(body.problem(f"{what}: expected {expected}, got {body.kind}"))
            return None
        mapping = body if isinstance(body, YMap) else None
        name_node = values.pop("name", None)
        name = entry.name
        if name_node is not None:
            named = self.substitute(name_node, ctx.params)
            if named is not _BAD:
                if isinstance(named, str) and named:
                    name = named
                else:
                    self.problems.append(name_node.problem(
                        f"'name' must be a string, got {describe(named)}"))
        kwargs: dict[str, Any] = {}
        # children
        if entry.arity == "composite" and child_keys:
            children: list[Any] = []
            for key in child_keys:
                cnode = values.pop(key, None)
                if cnode is None:
                    self.problems.append(at.problem(f"{what} needs '{key}': a node"))
                    children.append(None)
                    continue
                children.append(self.build(cnode, ctx, path, stack))
            kwargs["children"] = children
        elif entry.arity == "composite":
            children_node = children_node if children_node is not None else values.pop("children", None)
            if not isinstance(children_node, YList) or len(children_node) == 0:
                empty = children_node if isinstance(children_node, YList | YMap) else at
                self.problems.append(empty.problem(
                    f"{what} needs at least one child (a non-empty 'children' list)"))
                kwargs["children"] = []
            else:
                kwargs["children"] = [self.build(c, ctx, path, stack) for c in children_node]
        elif entry.arity == "decorator":
            cnode = values.pop("child", None)
            wrong = values.pop("children", None)
            kwargs["child"] = None
            if wrong is not None:
                self.problems.append(_key_node(mapping or at, "children").problem(
                    f"{what} is a decorator: it takes exactly one 'child', not 'children'"))
                self.scan_children(wrong, ctx, path, stack)
            elif cnode is None:
                self.problems.append(at.problem(f"{what} is a decorator: it needs exactly one 'child'"))
            elif isinstance(cnode, YList):
                self.problems.append(cnode.problem(
                    f"{what} is a decorator: 'child' must be one node, not a list"))
            else:
                kwargs["child"] = self.build(cnode, ctx, path, stack)
        else:
            for key in ("children", "child"):
                if key in values:
                    self.problems.append(_key_node(mapping or at, key).problem(
                        f"{what} is a leaf: it takes no '{key}'"))
                    values.pop(key)
        # node-valued params (e.g. eternal_guard's condition)
        node_params = {k for k, p in entry.params.items() if p.type is NodeRef}
        for key in node_params:
            if key in values:
                kwargs[key] = self.build(values.pop(key), ctx, path, stack)
            elif entry.params[key].required:
                self.problems.append(at.problem(f"{what} needs '{key}': a node"))
                kwargs[key] = None
        before = len(self.problems)
        params = self.check_params({k: p for k, p in entry.params.items() if k not in node_params},
                                   values, mapping or at, what, ctx.params,
                                   open_params=entry.open_params, whole=at)
        self.check_open_params(entry, params, mapping or at, at)
        own_problems = len(self.problems) > before
        if entry.name == "primitive" and isinstance(params.get("slot"), str):
            self.used_slots.append((params["slot"], values.get("slot", at)))
        children = [c.name for c in kwargs.get("children", []) if c is not None]
        writes = [ctx.key(k) for k in resolve_keys(entry.writes, params, children)]
        if own_problems or any(v is None for k, v in kwargs.items() if k in ("child", *node_params)) \
                or any(c is None for c in kwargs.get("children", [])):
            # Keep what the node would have written, so one mistake does not also
            # report "nothing writes it" for every key it provides.
            self.rejected_writes.update(writes)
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
            self.problems.append((where or at).problem(f"{what}: parameter {exc.param!r}: {exc}"))
            self.rejected_writes.update(writes)
            return None
        except Exception as exc:  # a node constructor rejecting its params
            self.problems.append(at.problem(f"{what} could not be built: {exc}"))
            self.rejected_writes.update(writes)
            return None
        required = tuple(k for k in entry.reads if not k.endswith("?"))
        reads = [ctx.key(k) for k in resolve_keys(required, params)]
        self.info[id(behaviour)] = NodeInfo(entry.name, type_node.file, type_node.line,
                                            type_node.col, reads, writes)
        return behaviour

    def check_open_params(self, entry: Entry, params: dict[str, Any], at: YNode,
                          whole: YNode) -> None:
        """Validate the extra params of ``primitive`` and ``observe`` against their targets."""
        if entry.name == "primitive":
            slot = params.get("slot")
            cls = self.primitive_classes.get(slot) if isinstance(slot, str) else None
            specs: Mapping[str, Param] = getattr(cls, "params", {}) or {} if cls else {}
            owner = f"primitive slot {slot!r}"
            fixed = set(entry.params)
        elif entry.name == "observe":
            pipeline = params.get("pipeline")
            if not isinstance(pipeline, str):
                return
            node = at.get("pipeline") if isinstance(at, YMap) else at
            pentry = self.lookup("perception", pipeline, node or at)
            if pentry is None:
                return
            specs, owner, fixed = pentry.params, f"perception pipeline {pipeline!r}", set(entry.params)
            cls = pentry.target
        else:
            return
        if cls is None:
            return
        for key in list(params):
            if key in fixed:
                continue
            knode = at.key_node(key) if isinstance(at, YMap) else at
            if key not in specs:
                known = ", ".join(specs) if specs else "none"
                self.problems.append(knode.problem(
                    f"{owner} has no parameter {key!r}{did_you_mean(key, specs)}; its parameters: {known}"))
                continue
            error = specs[key].check(params[key])
            if error:
                vnode = at.get(key) if isinstance(at, YMap) else None
                self.problems.append((vnode or knode).problem(f"{owner}: parameter {key!r} {error}"))
        for key, spec in specs.items():
            if key not in params:
                if spec.default is REQUIRED:
                    self.problems.append(whole.problem(f"{owner} needs parameter {key!r}"))
                else:
                    params[key] = spec.default

    def include(self, type_node: YNode, body: YNode | None, ctx: Context, path: Path,
                stack: tuple[Path, ...]) -> Any:
        if not isinstance(body, YMap) or "file" not in body:
            self.problems.append((body or type_node).problem(
                "include needs a mapping with 'file' (and optionally params, scope, remap, name)"))
            return None
        for key in body.entries:
            if key not in ("file", "params", "scope", "remap", "name"):
                self.problems.append(body.key_node(key).problem(
                    f"include has no field {key!r}"
                    f"{did_you_mean(key, ('file', 'params', 'scope', 'remap', 'name'))}"))
        file_value = self.substitute(body["file"], ctx.params)
        if not isinstance(file_value, str):
            self.problems.append(body["file"].problem("include 'file' must be a path string"))
            return None
        sub_path = (path.parent / file_value)
        resolved = sub_path.resolve()
        if resolved in stack:
            chain = " -> ".join(p.name for p in (*stack, resolved))
            self.problems.append(body["file"].problem(f"include cycle: {chain}"))
            return None
        if not sub_path.is_file():
            self.problems.append(body["file"].problem(f"included file not found: {sub_path}"))
            return None
        doc = self.read_file(sub_path)
        if doc is None:
            return None
        overrides = {}
        pnode = body.get("params")
        if isinstance(pnode, YMap):
            overrides = {k: self.substitute(v, ctx.params) for k, v in pnode.items()}
        elif pnode is not None:
            self.problems.append(pnode.problem("include 'params' must be a mapping"))
        sub_params = self.tree_params(doc, sub_path, overrides, top=False, at=pnode or body)
        scope_node = body.get("scope")
        scope_name = sub_path.stem
        if scope_node is not None:
            scope_name = self.scalar_str(scope_node, "include 'scope'") or scope_name
        remap: dict[str, str] = {}
        rnode = body.get("remap")
        if isinstance(rnode, YMap):
            for key, target in rnode.items():
                tname = self.scalar_str(target, f"remap target of {key!r}")
                if tname:
                    remap[key] = ctx.key(tname)
        elif rnode is not None:
            self.problems.append(rnode.problem("include 'remap' must be a mapping of key: parent_key"))
        sub_ctx = ctx.child(f"{ctx.scope}{scope_name}/", sub_params, remap)
        self.primitives_section(doc, sub_params, override=False)
        section = self.mapping(doc, "blackboard")
        if section is not None:
            for key, node in section.items():
                self.blackboard[sub_ctx.key(key)] = self.substitute(node, sub_params)
                self.provided.add(sub_ctx.key(key))
        # The subtree's inputs come from the including tree: its reads of them are
        # satisfied here, and check_blackboard checks that the includer provides them.
        for input_key in self.inputs(doc):
            self.include_inputs.append((sub_ctx.key(input_key), type_node, sub_path.name,
                                        input_key))
        built = self.build_root(doc, sub_ctx, sub_path, (*stack, resolved))
        if built is not None and "name" in body:
            built.name = self.scalar_str(body["name"], "'name'") or built.name
        return built

    # --------------------------------------------------------------- checks
    def check_slots(self) -> None:
        for slot, node in self.used_slots:
            if slot not in self.attempted:
                bound = ", ".join(self.bindings) or "none"
                self.problems.append(node.problem(
                    f"primitive slot {slot!r} is not bound{did_you_mean(slot, self.bindings)}; "
                    f"bind it under 'primitives:' (bound slots: {bound})"))
        known = self.declared_slots | {slot for slot, _ in self.used_slots}
        for slot in self.primitive_overrides:
            if slot and slot not in known:
                self.problems.append(_cli_node().problem(
                    f"--primitive {slot}=...: the tree has no primitive slot {slot!r}"
                    f"{did_you_mean(slot, known)}; its slots: {', '.join(sorted(known)) or 'none'}"))

    def check_blackboard(self) -> None:
        written = set(self.provided) | self.rejected_writes
        for info in self.info.values():
            written.update(info.writes)
        reported: set[str] = set()
        for key, include_node, sub_name, input_name in self.include_inputs:
            if key in written or key in reported:
                continue
            reported.add(key)
            self.problems.append(include_node.problem(
                f"{sub_name} takes input {input_name!r} ({key}) but nothing in the including "
                f"tree writes it{did_you_mean(key, written)}; write it, remap it to a key that "
                f"is written (remap: {{{input_name}: /key}}) or list it under 'inputs:'"))
        written |= {key for key, *_ in self.include_inputs}
        for info in sorted(self.info.values(), key=lambda i: (i.file, i.line, i.col)):
            for key in info.reads:
                if key not in written:
                    self.problems.append(Problem(info.file, info.line, info.col,
                        f"node {info.type!r} reads blackboard key {key!r} but nothing writes it"
                        f"{did_you_mean(key, written)}; declare it under 'inputs:' if it comes from outside"))
                    written.add(key)  # report each key once


def load_tree(path: str | Path, *, params: Mapping[str, Any] | None = None,
              primitives: Mapping[str, str] | None = None,
              world_params: Mapping[str, Any] | None = None, world: str | None = None,
              run: RunState | None = None, registry: Registry | None = None) -> LoadedTree:
    """Load and validate ``path`` (a file, or a shipped tree's name such as ``sort``);
    raise SourceFileError listing every problem.

    ``params``, ``primitives`` and ``world_params`` override the file's (as
    ``--param``, ``--primitive`` and ``--world-param`` do); ``world`` replaces the
    file's world type (``--world``: the tree's slots get the new world's default
    bindings, see :func:`bt_clutter.registry.register_world`): unknown names and
    values of the wrong type are problems too. Node types, primitives, worlds
    and pipelines come from ``registry`` (default: the run's, else the installed
    plugins').
    """
    try:
        path = tree_path(path)
    except FileNotFoundError as exc:
        raise SourceFileError([Problem(str(path), 1, 1, str(exc))]) from None
    if run is None:
        run = RunState() if registry is None else RunState(registry=registry)
    elif registry is not None:
        run.registry = registry
    ctx = Context(run=run)
    loader = _Loader(ctx, params or {}, primitives or {}, world_params or {}, world)
    if not path.is_file():
        raise SourceFileError([Problem(str(path), 1, 1, "no such tree file")])
    built = loader.load_root_file(path)
    ctx = built["ctx"]
    for slot, cls in loader.primitive_classes.items():
        ctx.run.primitives[slot] = cls()
    paths = unique_paths(built["root"])
    for key, info in loader.info.items():
        info.path = paths.get(key, "")
    return LoadedTree(
        path=path, name=built["name"], doc=built["doc"], root=built["root"], ctx=ctx,
        world_type=built["world_type"], world_params=built["world_params"],
        params=built["params"], bindings=dict(loader.bindings), blackboard=loader.blackboard,
        info=loader.info, paths=paths,
    )
