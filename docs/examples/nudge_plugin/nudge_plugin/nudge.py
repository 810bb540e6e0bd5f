"""``nudge_plugin.nudge``: push the target a short distance, one step per tree tick.

A template primitive: it runs on any world (it needs no capability) and moves
nothing real, so its tree runs on the ``clock`` world in a second. Replace the
body of ``execute`` with your robot's motions (``bt_clutter.contracts``: an
``ArmRobot``'s ``move_to``, a ``GridRobot``'s ``move``) and add the capability
it then needs to ``requires=``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from bt_clutter.contracts import Robot
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.registry import register_primitive


@dataclass(frozen=True)
class NudgeParams:
    """What a tree may set on a ``nudge`` node; the loader checks types and ranges."""

    distance: float = param(0.05, doc="how far to push", minimum=0.0, unit="m")
    step: float = param(0.01, doc="how far one tick pushes", minimum=0.001, unit="m")
    reach: float = param(0.3, doc="the longest push the robot can make", minimum=0.0, unit="m")


@dataclass(kw_only=True)
class NudgePlan(Plan):
    """What ``plan`` decided; ``execute`` reads nothing else."""

    distance: float
    ticks: int


@register_primitive("nudge_plugin.nudge", params=NudgeParams, requires=(),
                    doc="Push the target `distance` metres, `step` metres per tick.")
class Nudge:
    def plan(self, belief: Any, target: Any, params: NudgeParams) -> NudgePlan:
        """Pure: decides from the target (and the belief) only, never the world."""
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "nothing to nudge")
        if params.distance > params.reach:
            raise PrimitiveFailure(FailureReason.UNREACHABLE,
                                   f"{params.distance} m is beyond the reach of {params.reach} m")
        ticks = max(1, math.ceil(params.distance / params.step - 1e-9))
        return NudgePlan("nudge_plugin.nudge", target, distance=params.distance, ticks=ticks)

    def execute(self, robot: Robot, plan: NudgePlan) -> Execution:
        """A generator: one ``yield`` per tree tick; the return value is the outcome."""
        for _ in range(plan.ticks):
            yield  # a real robot moves one control step here
        return {"nudged": plan.target, "distance": plan.distance}

    def halt(self, robot: Robot) -> None:
        """The tree pre-empted the push: stop the robot where it is."""
        robot.halt()
