"""What one load shares between its stages: the problems met so far, the bindings made,
the nodes built, and the command line's overrides.

Every stage (:mod:`~bt_clutter.loading.source`, :mod:`~bt_clutter.loading.parameters`,
:mod:`~bt_clutter.loading.world`, :mod:`~bt_clutter.loading.bindings`,
:mod:`~bt_clutter.loading.blackboard`, :mod:`~bt_clutter.loading.build`) is a set of
functions over one :class:`LoadState`; none raises for a problem in the file: each
appends it here, so every problem of a file is reported at once.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from bt_clutter.context import Context
from bt_clutter.registry import KIND_NAMES, Entry, Registry
from bt_clutter.yamlsrc import Problem, YMap, YNode, YScalar, did_you_mean

BAD = object()  # a value already reported as a problem
COMMAND_LINE = "<command line>"  # where --param / --primitive / --world-param problems point


def key_node(node: YNode, key: str) -> YNode:
    """Where ``key`` is written in a mapping (the mapping itself otherwise)."""
    return node.key_node(key) if isinstance(node, YMap) else node


def cli_node(text: str = "") -> YScalar:
    """A position on the command line, for problems of its overrides."""
    return YScalar(COMMAND_LINE, 1, 1, text)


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
    params: dict[str, Any] = field(default_factory=dict)  # its parameters, substituted (render)


@dataclass(frozen=True)
class IncludeSite:
    """An include written in the root file: where problems caused by the including
    tree's wiring of the subtree under it point (with the ``remap:`` that fixes them)."""

    node: YNode  # the include's key in the root file
    name: str  # the included tree ("shelf_search") or file ("sub.yaml")
    scope: str  # the subtree's absolute scope ("/search/")
    remap: dict[str, str]  # subtree key -> absolute key in the including tree


@dataclass
class WorldBinding:
    """The world type the tree runs against (its own, or ``--world``'s)."""

    name: str
    entry: Entry
    rebound: bool = False  # named by --world instead of the tree
    # the world's checked parameters with its defaults, once its section is checked:
    # for checks across the tree and its world (a pipeline's prior against the world's)
    params: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        return f"world {self.name!r}" + (" (--world)" if self.rebound else "")


@dataclass
class LoadState:
    """The state of one load (see the module docstring)."""

    ctx: Context
    param_overrides: dict[str, Any]
    primitive_overrides: dict[str, str]
    world_overrides: dict[str, Any]
    world_override: str | None = None  # --world: another world type for the tree
    world_slots: dict[str, str] | None = None  # its default slots, when rebound
    world: WorldBinding | None = None  # the world the tree binds, once known
    problems: list[Problem] = field(default_factory=list)
    info: dict[int, NodeInfo] = field(default_factory=dict)  # id(behaviour) -> info
    bindings: dict[str, str] = field(default_factory=dict)  # slot -> implementation spec
    binding_nodes: dict[str, YNode] = field(default_factory=dict)
    primitive_classes: dict[str, type] = field(default_factory=dict)
    attempted: set[str] = field(default_factory=set)  # slots with a binding (valid or reported)
    declared_slots: set[str] = field(default_factory=set)  # slots named in any primitives: section
    used_slots: list[tuple[str, YNode]] = field(default_factory=list)
    provided: set[str] = field(default_factory=set)  # absolute keys given from outside
    rejected_writes: set[str] = field(default_factory=set)  # declared writes of rejected nodes
    # (absolute key, include node, subtree file, input name): a subtree's inputs,
    # which the including tree must provide.
    # The root-file include it sits under, if the subtree is nested in another one.
    include_inputs: list[tuple[str, YNode, str, str, IncludeSite | None]] = field(
        default_factory=list)
    includes: list[IncludeSite] = field(default_factory=list)  # root-file includes being built
    sites: dict[int, IncludeSite] = field(default_factory=dict)  # id(behaviour) -> site
    slot_sites: dict[int, IncludeSite] = field(default_factory=dict)  # id(slot's node) -> site
    root_world: str | None = None  # the type the root file's own `world:` names
    blackboard: dict[str, Any] = field(default_factory=dict)  # absolute key -> initial value

    @classmethod
    def start(cls, ctx: Context, param_overrides: Mapping[str, Any],
              primitive_overrides: Mapping[str, str], world_overrides: Mapping[str, Any],
              world: str | None = None) -> LoadState:
        return cls(ctx, dict(param_overrides), dict(primitive_overrides), dict(world_overrides),
                   world)

    @property
    def registry(self) -> Registry:
        return self.ctx.run.registry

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
