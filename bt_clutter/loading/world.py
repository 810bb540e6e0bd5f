"""The world a tree binds: its ``world:`` section (or ``--world``), its parameters, and
the capabilities it provides against those its nodes and primitives require.

    world: {type: tabletop, sort_by: size}

A world type's parameters are checked like a node's; ``--world TYPE`` replaces the
tree's world with the new type's ``rebind_params`` and default slots
(:func:`bt_clutter.registry.register_world`). Once known, the world is
``state.world``: nodes and primitives that ``require`` a capability it does not
``provide`` are refused where they are written.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from bt_clutter.contracts import capability_summary
from bt_clutter.loading.parameters import check_params
from bt_clutter.loading.source import scalar_str
from bt_clutter.loading.state import LoadState, WorldBinding, cli_node
from bt_clutter.registry import Entry
from bt_clutter.yamlsrc import YMap, YNode, YScalar, did_you_mean


def world_section(state: LoadState, doc: YMap,
                  params: Mapping[str, Any]) -> tuple[str | None, dict[str, Any]]:
    """The tree's world type and its checked parameters (``--world`` may replace it)."""
    node = doc.get("world")
    tree_type = written_type(node)
    state.root_world = tree_type
    if state.world_override is not None and tree_type != state.world_override:
        return rebound_world(state, state.world_override, tree_type)
    if node is None:
        if state.world_overrides:
            state.problems.append(cli_node().problem(
                "--world-param: the tree names no world (add 'world: {type: ...}')"))
        return None, {}
    node_type: YNode
    if isinstance(node, YScalar):
        node_type, body = node, YMap(node.file, node.line, node.col)
    elif isinstance(node, YMap) and "type" in node:
        node_type, body = node["type"], node
    else:
        state.problems.append(node.problem("'world' must be a world type name or a mapping "
                                           "with 'type' and its parameters"))
        return None, {}
    type_name = scalar_str(state, node_type, "world type")
    if type_name is None:
        return None, {}
    entry = state.lookup("world", type_name, node_type)
    if entry is None:
        return None, {}
    state.world = WorldBinding(type_name, entry)
    values = {k: v for k, v in body.items() if k != "type"}
    what = f"world {type_name!r}"
    before = len(state.problems)
    checked = check_params(state, entry.params, values, body, what, params,
                           fill_defaults=False, whole=node_type)
    checked.update(command_line_world_params(state, entry, what, state.world_overrides,
                                             cli_node()))
    if len(state.problems) == before:
        for message in world_constraints(entry, checked):
            state.problems.append(node_type.problem(f"{what}: {message}"))
    state.world.params = with_defaults(entry, checked)
    return type_name, checked


def with_defaults(entry: Entry, checked: Mapping[str, Any]) -> dict[str, Any]:
    """A world's parameters as its factory will see them: defaults, then the checked."""
    merged = {k: p.default for k, p in entry.params.items() if not p.required}
    merged.update(checked)
    return merged


def written_type(node: YNode | None) -> str | None:
    """The world type a ``world:`` section names (None: none, or not a string)."""
    if isinstance(node, YMap):
        node = node.get("type")
    if isinstance(node, YScalar) and isinstance(node.value, str) and node.value:
        return node.value
    return None


def included_world(state: LoadState, doc: YMap, params: Mapping[str, Any], include_node: YNode,
                   sub_name: str) -> bool:
    """An included tree's ``world:``: absent, or the root file's world type (or
    ``--world``'s when the root file names none; its
    parameters are checked against that type, but the run's world is the root
    file's: they set nothing). A different type, or a world the root file does
    not name, is a problem at the include line of the root file; False then (the
    subtree's nodes are not checked against a world they were not written for)."""
    node = doc.get("world")
    if node is None:
        return True
    sub_type = written_type(node)
    where = f"{node.file}:{node.line}:{node.col}"
    if sub_type is None:
        state.problems.append(node.problem("'world' must be a world type name or a mapping "
                                           "with 'type' and its parameters"))
        return True
    root = state.root_world or state.world_override  # --world rebinds the whole tree
    if root is None:
        state.problems.append(include_node.problem(
            f"included tree {sub_name!r} is written for world {sub_type!r} ({where}) but the "
            f"including tree names no world: add 'world: {{type: {sub_type}}}' to it"))
        return False
    if sub_type != root:
        state.problems.append(include_node.problem(
            f"included tree {sub_name!r} is written for world {sub_type!r} ({where}), not for "
            f"the including tree's world {root!r}: include a tree written for world {root!r} "
            "or for no world"))
        return False
    entry = state.registry.get("world", sub_type)
    if entry is not None and isinstance(node, YMap):
        values = {k: v for k, v in node.items() if k != "type"}
        check_params(state, entry.params, values, node, f"world {sub_type!r}", params,
                     fill_defaults=False, whole=node["type"])
    return True


def command_line_world_params(state: LoadState, entry: Entry, what: str,
                              values: dict[str, Any], cli: YNode) -> dict[str, Any]:
    """The world parameters given on the command line (or a world's rebind
    defaults), each checked against the world's declared parameters."""
    checked: dict[str, Any] = {}
    for key, value in values.items():
        if key not in entry.params:
            known = ", ".join(entry.params) or "none"
            state.problems.append(cli.problem(
                f"--world-param {key}: {what} has no parameter {key!r}"
                f"{did_you_mean(key, entry.params)}; its parameters: {known}"))
            continue
        error = entry.params[key].check(value)
        if error:
            state.problems.append(cli.problem(f"--world-param {key}: {what}: parameter "
                                              f"{key!r} {error}"))
            continue
        checked[key] = value
    return checked


def world_constraints(entry: Entry, checked: dict[str, Any]) -> list[str]:
    """Constraints between a world's parameters (e.g. objects <= rows x cols),
    checked at load time so that `validate` catches what the world's constructor
    would raise."""
    check = getattr(entry.target, "check_params", None)
    if not callable(check):
        return []
    return list(check(with_defaults(entry, checked)) or ())


def rebound_world(state: LoadState, type_name: str,
                  tree_type: Any) -> tuple[str | None, dict[str, Any]]:
    """``--world TYPE`` replacing the tree's world: the world starts from its own
    ``rebind_params`` (then ``--world-param``), and the tree's slots get its default
    bindings (``--primitive`` still wins)."""
    cli = cli_node(type_name)
    entry = state.lookup("world", type_name, cli, "" if tree_type is None else
                         f" (--world replaces the tree's world {tree_type!r})")
    if entry is None:
        return None, {}
    state.world = WorldBinding(type_name, entry, rebound=True)
    what = f"world {type_name!r}"
    state.world_slots = dict(entry.slots)
    values = dict(entry.rebind_params)
    values.update(state.world_overrides)
    before = len(state.problems)
    checked = command_line_world_params(state, entry, what, values, cli)
    if len(state.problems) == before:
        for message in world_constraints(entry, checked):
            state.problems.append(cli.problem(f"--world {type_name}: {what}: {message}"))
    state.world.params = with_defaults(entry, checked)
    return type_name, checked


def provided(world: WorldBinding, capability: type) -> bool:
    """Whether the world declares ``capability`` (or a protocol derived from it)."""
    return any(capability in have.__mro__ for have in world.entry.provides)


def check_requires(state: LoadState, requires: Sequence[type], where: YNode, what: str) -> None:
    """A problem at ``where`` for each capability in ``requires`` the tree's world does
    not provide (nothing to check when the tree names no world)."""
    world = state.world
    if world is None:
        return
    have = ", ".join(c.__name__ for c in world.entry.provides) or "none"
    for capability in requires:
        if not provided(world, capability):
            state.problems.append(where.problem(
                f"{what} needs a world that provides {capability_summary(capability)}; "
                f"{world.describe()} does not (it provides: {have})"))
