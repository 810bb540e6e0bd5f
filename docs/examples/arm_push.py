"""``docs.push_x``: push one perceived brick along +X with the closed fingers.

The tutorial's arm primitive (docs/primitives.md, "On an arm"): it plans on the
tabletop's belief and moves through the :class:`~bt_clutter.contracts.ArmRobot`
protocol only, so it needs a world with an arm (``requires=(HasArm,)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bt_clutter.beliefs.table import Brick, TableBelief
from bt_clutter.contracts import ArmRobot, HasArm
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.registry import register_primitive

GAP = 0.015  # fingers start this far behind the brick's back face, metres
LIFT = 0.08  # approach and retreat this far above the push line, metres


@dataclass(frozen=True)
class PushXParams:
    distance: float = param(0.04, doc="how far to push", minimum=0.0, maximum=0.15, unit="m")
    speed: float = param(0.05, doc="speed along the push", minimum=0.005, unit="m/s")


@dataclass(kw_only=True)
class PushXPlan(Plan):
    brick: int
    above: np.ndarray  # grasp-target positions, world frame, in the order the hand visits
    start: np.ndarray
    end: np.ndarray
    speed: float


def find_brick(belief: object, target: object) -> Brick:
    """The target as a brick of the belief: a ``Brick``, or a brick id."""
    if not isinstance(belief, TableBelief):
        raise PrimitiveFailure(FailureReason.NO_TARGET, "needs a tabletop belief (observe first)")
    if isinstance(target, Brick):
        return target
    if isinstance(target, int) and not isinstance(target, bool):
        found = [b for b in belief.bricks if b.id == target]
        if not found:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"no brick {target} in the belief")
        return found[0]
    raise PrimitiveFailure(FailureReason.NO_TARGET, f"expected a brick or its id, got {target!r}")


@register_primitive("docs.push_x", params=PushXParams, requires=(HasArm,),
                    doc="Push one brick `distance` metres along +X with the closed fingers.")
class PushX:
    def plan(self, belief: object, target: object, params: PushXParams) -> PushXPlan:
        brick = find_brick(belief, target)
        mid_height = brick.top_z - brick.extent[2] / 2.0  # where the fingertips push
        start = np.array([brick.centroid[0] - brick.extent[0] / 2.0 - GAP, brick.centroid[1],
                          mid_height + PANDA_HAND.fingertip_below_target])
        end = start + np.array([params.distance, 0.0, 0.0])
        return PushXPlan("docs.push_x", target, brick=brick.id, above=start + [0.0, 0.0, LIFT],
                         start=start, end=end, speed=params.speed)

    def execute(self, robot: ArmRobot, plan: PushXPlan) -> Execution:
        for pose in (plan.above, plan.start, plan.end):
            if not robot.can_reach(pose):  # IK only: the arm stays still
                raise PrimitiveFailure(FailureReason.UNREACHABLE, f"cannot reach {pose.round(3)}")
        yield from robot.close_gripper(grasp=False)  # closed fingers push
        yield from robot.transit_to(plan.above)
        yield from robot.move_to(plan.start, speed=plan.speed)
        yield from robot.move_to(plan.end, speed=plan.speed)
        yield from robot.go_home()  # out of the camera's view for the next observation
        return {"pushed": plan.brick, "by": float(plan.end[0] - plan.start[0])}

    def halt(self, robot: ArmRobot) -> None:
        robot.halt()
