"""What a node can reach besides the blackboard: the run's context.

A :class:`Context` is what every node gets at construction. Run-wide state
(registry, world, clock, recorder, random streams, primitive instances, event log) lives in one
shared :class:`RunState`; each included subtree gets a child context that
differs only in blackboard scope, key remapping and parameters. While a tree
is only validated there is no world: nodes must not touch ``ctx.world`` in
their constructor, only when ticked.

A node reaches what a world offers beyond the :class:`~bt_clutter.contracts.World`
protocol through the capability it declared (``requires=`` of ``register_node``),
typed: ``ctx.world_as(HasArm).robot.gripper``; ``ctx.world_if(HasTray)`` for a
capability it can do without (None when the world lacks it).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple, TypeVar, cast

import numpy as np

from bt_clutter.clock import SimClock
from bt_clutter.contracts import CapabilityError, World, capability_summary, satisfies
from bt_clutter.recording import NullRecorder
from bt_clutter.registry import Registry, default_registry
from bt_clutter.seeds import Streams


@dataclass(slots=True)
class Event:
    """One line of the event log: what happened to which node, when (tick, sim time)."""

    tick: int
    sim_time: float
    node: str  # the node's unique path ("sort/one round/pick isolated bricks")
    kind: str  # started | succeeded | failed | halted | error | interrupted
    message: str = ""
    seq: int = 0  # order of occurrence within the run

    def text(self) -> str:
        """``[failed] tumble(axis=x): unreachable: ...   (in sort/one round/...)``: the
        node and what happened first, where it sits in the tree after."""
        parent, _, leaf = self.node.rpartition("/")
        body = f"[{self.kind}] {leaf}" + (f": {self.message}" if self.message else "")
        return body + (f"   (in {parent})" if parent else "")


class Transition(NamedTuple):
    """One status change of one node, as py_trees made it (BehaviorTree.CPP's
    StatusChangeLogger records the same: previous and new status, with the time)."""

    tick: int
    sim_time: float
    node: str
    previous: str  # "INVALID", "RUNNING", "SUCCESS", "FAILURE"
    status: str


class PrimitiveCall(NamedTuple):
    """One execution of a primitive by a ``primitive`` node, from its plan to its end:
    what a test of a tree checks (:mod:`bt_clutter.testing`)."""

    slot: str
    primitive: str  # the implementation bound to the slot ("testing.scripted")
    target: Any  # what the node read from its ``target`` key (None: it names none)
    outcome: str  # "success", "failure" (planning or execution) or "halted"
    reason: str | None  # the FailureReason value of a failure
    tick: int  # the tick it ended on
    node: str  # the node's unique path
    started: int  # the tick it planned on
    message: str = ""  # a failure's text ("empty_grasp: scripted failure")


T = TypeVar("T")

_LEVELS = {"failed": "WARN", "halted": "WARN", "error": "ERROR", "interrupted": "WARN"}


@dataclass
class RunState:
    """Mutable state shared by every context of one run."""

    registry: Registry = field(default_factory=default_registry)
    world: World | None = None
    clock: SimClock = field(default_factory=SimClock)
    streams: Streams = field(default_factory=lambda: Streams(0))  # bt_clutter.seeds
    recorder: NullRecorder = field(default_factory=NullRecorder)
    primitives: dict[str, Any] = field(default_factory=dict)  # slot -> instance
    tick: int = 0
    events: list[Event] = field(default_factory=list)
    transitions: list[Transition] = field(default_factory=list)
    paths: dict[int, str] = field(default_factory=dict)  # id(behaviour) -> unique path
    # slot -> {"executions": n, "successes": n, "failures": {reason: n}, "plan_failures": n,
    #          "errors": n}
    primitive_stats: dict[str, dict[str, Any]] = field(default_factory=dict)
    calls: list[PrimitiveCall] = field(default_factory=list)  # every execution, as it ended
    bindings: dict[str, str] = field(default_factory=dict)  # slot -> implementation name
    # What nodes report about their own work (planning time, plans per horizon), added
    # to the summary's metrics. Belief-side counts only: ground truth is the world's.
    metrics: dict[str, Any] = field(default_factory=dict)
    errors: int = 0  # exceptions caught inside nodes
    _logged: int = 0  # events already sent to the recording
    _seq: int = 0

    def node_path(self, node: Any) -> str:
        """The unique path of a behaviour (its name when it has none), or ``node`` itself."""
        if isinstance(node, str):
            return node
        return self.paths.get(id(node)) or str(getattr(node, "name", node))

    def next_seq(self) -> int:
        """A place in the order of events, taken now for an event that may follow."""
        self._seq += 1
        return self._seq

    def event(self, node: Any, kind: str, message: str = "", seq: int | None = None,
              tick: int | None = None, sim_time: float | None = None) -> Event:
        """Append to the event log (sent to the recording's ``bt/events`` at the end of
        the tick, each line stamped with its own tick and sim time). ``seq``, ``tick``
        and ``sim_time`` back-date an event to when it happened (a start that is only
        known to matter once the node is still running at the end of its tick)."""
        event = Event(self.tick if tick is None else tick,
                      self.clock.now if sim_time is None else sim_time,
                      self.node_path(node), kind, message,
                      self.next_seq() if seq is None else seq)
        self.events.append(event)
        if kind == "error":
            self.errors += 1
        return event

    def flush_events(self) -> None:
        """Put the events of the last tick in the order they happened and send them to
        the recording."""
        fresh = self.events[self._logged:]
        if any(a.seq > b.seq for a, b in zip(fresh, fresh[1:], strict=False)):
            self.events[self._logged:] = sorted(fresh, key=lambda e: e.seq)
        if self.recorder.enabled:
            for event in self.events[self._logged:]:
                self.recorder.set_time(event.tick, event.sim_time)
                # The tick leads the line: the viewer's narrow tick column cuts it short.
                self.recorder.text("bt/events", f"#{event.tick:<5d} {event.text()}",
                                   level=_LEVELS.get(event.kind, "INFO"))
        self._logged = len(self.events)

    def attach_world(self, world: World) -> None:
        self.world = world
        self.clock = world.clock


@dataclass
class Context:
    run: RunState = field(default_factory=RunState)
    params: Mapping[str, Any] = field(default_factory=dict)
    scope: str = "/"
    remap: Mapping[str, str] = field(default_factory=dict)

    @property
    def world(self) -> World | None:
        return self.run.world

    def world_as(self, capability: type[T]) -> T:
        """The run's world as ``capability`` (a protocol the node declared in its
        ``requires``); CapabilityError when there is no world or it lacks it (the loader
        refuses such a tree when it names its world)."""
        world = self.run.world
        if not satisfies(world, capability):
            what = "no world" if world is None else f"world {type(world).__name__}"
            raise CapabilityError(f"{what}: needs a world that provides "
                                  f"{capability_summary(capability)}")
        return cast(T, world)

    def world_if(self, capability: type[T]) -> T | None:
        """The run's world as ``capability`` when it has it, else None (a capability the
        node uses when present: the shelf's tray, its reach model)."""
        world = self.run.world
        return cast(T, world) if satisfies(world, capability) else None

    @property
    def clock(self) -> SimClock:
        return self.run.clock

    def node_rng(self, node: Any) -> np.random.Generator:
        """The random stream of ``node``, named by its unique path (adding a node to
        the tree does not change what another draws)."""
        return self.run.streams.node(self.run.node_path(node))

    @property
    def recorder(self) -> NullRecorder:
        return self.run.recorder

    @property
    def primitives(self) -> Mapping[str, Any]:
        return self.run.primitives

    def key(self, name: str) -> str:
        """The absolute blackboard key a node's logical key ``name`` refers to."""
        if name.startswith("/"):
            return name
        if name in self.remap:
            return self.remap[name]
        return self.scope + name

    def child(self, scope: str, params: Mapping[str, Any], remap: Mapping[str, str]) -> Context:
        return replace(self, scope=scope, params=dict(params), remap=dict(remap))

    def event(self, node: Any, kind: str, message: str = "") -> Event:
        return self.run.event(node, kind, message)
