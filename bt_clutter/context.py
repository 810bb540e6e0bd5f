"""What a node can reach besides the blackboard: the run's context.

One :class:`Context` is made per run (and one child per included subtree,
which differs only in blackboard scope, key remapping and parameters). When a
tree is only validated, ``world`` is None: nodes must not touch the world in
their constructor.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from bt_clutter.clock import SimClock
from bt_clutter.recording import NullRecorder


@dataclass
class Event:
    tick: int
    sim_time: float
    node: str
    kind: str  # started | succeeded | failed | error | info
    message: str = ""


@dataclass
class RunState:
    """Mutable state shared by every context of one run."""

    tick: int = 0
    events: list[Event] = field(default_factory=list)
    # slot -> {"executions": n, "successes": n, "failures": {reason: n}}
    primitive_stats: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass
class Context:
    world: Any = None
    clock: SimClock = field(default_factory=SimClock)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    recorder: NullRecorder = field(default_factory=NullRecorder)
    params: Mapping[str, Any] = field(default_factory=dict)
    primitives: Mapping[str, Any] = field(default_factory=dict)
    scope: str = "/"
    remap: Mapping[str, str] = field(default_factory=dict)
    run: RunState = field(default_factory=RunState)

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
        ev = Event(self.run.tick, self.clock.now, node, kind, message)
        self.run.events.append(ev)
        level = {"failed": "WARN", "error": "ERROR"}.get(kind, "INFO")
        text = f"[{kind}] {node}" + (f": {message}" if message else "")
        self.recorder.text("bt/events", text, level=level)
