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
    if state.world_override is not None:
        tree_type = None
        if isinstance(node, YScalar):
            tree_type = node.value
        elif isinstance(node, YMap):
            type_node = node.get("type")
            tree_type = type_node.value if isinstance(type_node, YScalar) else None
        if tree_type != state.world_override:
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
    return type_name, checked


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
    merged = {k: p.default for k, p in entry.params.items() if not p.required}
    merged.update(checked)
    return list(check(merged) or ())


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
