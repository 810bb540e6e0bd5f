"""What a node can reach besides the blackboard: the run's context.

A :class:`Context` is what every node gets at construction. Run-wide state
(registry, world, clock, recorder, rng, primitive instances, event log) lives in one
shared :class:`RunState`; each included subtree gets a child context that
differs only in blackboard scope, key remapping and parameters. While a tree
is only validated there is no world: nodes must not touch ``ctx.world`` in
their constructor, only when ticked.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from bt_clutter.clock import SimClock
from bt_clutter.recording import NullRecorder
from bt_clutter.registry import Registry, default_registry


@dataclass
class Event:
    tick: int
    sim_time: float
    node: str
    kind: str  # started | succeeded | failed | error | interrupted
    message: str = ""


@dataclass
class RunState:
    """Mutable state shared by every context of one run."""

    registry: Registry = field(default_factory=default_registry)
    world: Any = None
    clock: SimClock = field(default_factory=SimClock)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    recorder: NullRecorder = field(default_factory=NullRecorder)
    primitives: dict[str, Any] = field(default_factory=dict)  # slot -> instance
    tick: int = 0
    events: list[Event] = field(default_factory=list)
    # slot -> {"executions": n, "successes": n, "failures": {reason: n}}
    primitive_stats: dict[str, dict[str, Any]] = field(default_factory=dict)
    # What nodes report about their own work (planning time, plans per horizon), added
    # to the summary's metrics. Belief-side counts only: ground truth is the world's.
    metrics: dict[str, Any] = field(default_factory=dict)

    def event(self, node: str, kind: str, message: str = "") -> None:
        """Append to the event log and the recording's ``bt/events``."""
        self.events.append(Event(self.tick, self.clock.now, node, kind, message))
        if self.recorder.enabled:
            level = {"failed": "WARN", "error": "ERROR"}.get(kind, "INFO")
            text = f"[{kind}] {node}" + (f": {message}" if message else "")
            self.recorder.text("bt/events", text, level=level)

    def attach_world(self, world: Any) -> None:
        self.world = world
        self.clock = world.clock


@dataclass
class Context:
    run: RunState = field(default_factory=RunState)
    params: Mapping[str, Any] = field(default_factory=dict)
    scope: str = "/"
    remap: Mapping[str, str] = field(default_factory=dict)

    @property
    def world(self) -> Any:
        return self.run.world

    @property
    def clock(self) -> SimClock:
        return self.run.clock

    @property
    def rng(self) -> np.random.Generator:
        return self.run.rng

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

    def event(self, node: str, kind: str, message: str = "") -> None:
        self.run.event(node, kind, message)
