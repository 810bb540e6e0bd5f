"""Test doubles that ship with the executive: a clock-only world and a scripted primitive.

``world: clock`` gives a tree a simulated clock and nothing else, for trees of
pure logic and for tests. The ``testing.scripted`` primitive runs for
``steps`` ticks (each advancing the clock by ``dt``) and then succeeds or fails
with a given reason, so trees' failure handling is tested deterministically::

    primitives: {spread: testing.scripted}
    ... - primitive: {slot: spread, steps: 3, fail: empty_grasp}
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from bt_clutter.clock import SimClock
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.registry import register_primitive, register_world


class ClockWorld:
    """A world with a simulated clock, no sensors and a robot that only counts."""

    slot_metrics: ClassVar[Mapping[str, str]] = {}

    def __init__(self, seed: int = 0) -> None:
        self.clock = SimClock()
        self.robot = self
        self.seed = seed
        self.moves = 0
        self.halts = 0

    def observe(self) -> dict[str, Any]:
        return {"time": self.clock.now, "moves": self.moves}

    def metrics(self) -> dict[str, Any]:
        return {"moves": self.moves, "halts": self.halts}

    def progress(self) -> str:
        return f"moves {self.moves}"

    def log_to(self, recorder: Any) -> None:
        recorder.scalar("world/moves", self.moves)

    def halt(self) -> None:
        self.halts += 1

    def idle(self, seconds: float) -> None:
        self.clock.advance(seconds)

    def close(self) -> None: ...


@register_world("clock", doc="A world with only a simulated clock (pure-logic trees, tests).")
def make_clock_world(scene: Any, seed: int, gui: bool = False) -> ClockWorld:
    return ClockWorld(seed)


@dataclass(frozen=True)
class ScriptedParams:
    """Parameters of ``testing.scripted``."""

    steps: int = param(1, doc="ticks the execution takes")
    dt: float = param(0.1, doc="simulated seconds per tick", unit="s")
    fail: str | None = param(None, doc="failure reason to end with (null: succeed)",
                             choices=tuple(r.value for r in FailureReason))
    fail_in_plan: bool = param(False, doc="fail while planning instead")


@dataclass(kw_only=True)
class ScriptedPlan(Plan):
    steps: int
    dt: float
    fail: str | None


@register_primitive("testing.scripted", params=ScriptedParams)
class ScriptedPrimitive:
    """Run `steps` ticks of `dt` simulated seconds, then succeed or fail with `fail`."""

    def plan(self, belief: Any, target: Any, params: ScriptedParams) -> ScriptedPlan:
        if params.fail and params.fail_in_plan:
            raise PrimitiveFailure(params.fail, "scripted planning failure")
        return ScriptedPlan("testing.scripted", target, steps=params.steps, dt=params.dt,
                            fail=params.fail)

    def execute(self, robot: Any, plan: ScriptedPlan) -> Execution:
        for _ in range(plan.steps):
            robot.clock.advance(plan.dt)
            yield
        if plan.fail:
            raise PrimitiveFailure(plan.fail, "scripted failure")
        robot.moves += 1
        return {"target": plan.target}

    def halt(self, robot: Any) -> None:
        robot.halt()
