"""``tabletop.pick_drop``: pick one brick top-down and drop it into the bin of its label.

Thesis 2.5.2 ("Pick and Drop"): an uncluttered region is cleared by picking
its objects one by one and dropping each into the bin of its colour or size.

``plan`` (pure, on the belief) chooses the brick -- the given one, the most
isolated brick of a given region, or the most isolated brick on the table --
and the grasp: the centre of the brick's visible top face, the hand turned to
the brick's principal axis (``Brick.yaw``) so the fingers close across its
short side, fingertips a few millimetres above the brick's bottom. A
:class:`~bt_clutter.geometry.grasp.Grasp` target (a grasp perception found
feasible, ``list_pickable``) gives the pose, the yaw and the approach opening.

``execute`` opens the gripper, moves above the brick (joint space), descends
in a straight line, closes, lifts and reads the sensed gripper width:

* about zero: nothing between the fingers -> ``EMPTY_GRASP``;
* much wider than one brick: two bricks -> still carried to the bin of the
  target brick's perceived label (sorting by colour accepts same-colour
  doubles), then ``DOUBLE_GRASP`` (unless ``fail_on_double`` is false);
* the width collapsing while carrying: the brick slipped -> ``OBJECT_LOST``.

It then opens above the bin (``robot.bins[label]``, a priori knowledge; the
label is ``brick.label(sort_by)`` with ``sort_by`` from the params or the
robot) and returns home, out of the camera's view. Outcome::

    {"brick": 3, "label": "red", "color": "red", "size": "2x4", "grasp_width": 0.0285,
     "double": False}

(``color`` and ``size``: the brick as perception classified it when planning.)
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_WIDTH
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.geometry.grasp import Grasp
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import (
    ArmPrimitive,
    guarded,
    require_reachable,
    resolve_brick,
    top_center,
)
from bt_clutter.registry import register_primitive

# Simulated seconds the open hand waits over the bin so the brick falls clear.
RELEASE_WAIT = 0.3
# The pre-grasp and the lift are at least this high above the table and the grasp (m).
MIN_APPROACH_HEIGHT = 0.08


@dataclass(frozen=True)
class PickDropParams:
    """Parameters of ``tabletop.pick_drop``."""

    sort_by: Literal["color", "size"] | None = param(
        None, doc="'color' or 'size'; null: the robot's (the world's) setting")
    approach_height: float = param(0.10, doc="height above the brick top of the pre-grasp pose",
                                   unit="m")
    lift_height: float = param(0.15, doc="height above the table to lift to before carrying",
                               unit="m")
    finger_clearance: float = param(0.004, doc="fingertips this far above the brick's bottom",
                                    unit="m")
    speed: float = param(0.30, doc="speed of free motions", unit="m/s")
    approach_speed: float = param(0.10, doc="speed of the descent and lift", unit="m/s")
    empty_width: float = param(0.008, doc="a sensed width below this after lifting is an empty "
                               "grasp", unit="m")
    double_ratio: float = param(1.5, doc="a width above this many brick widths is a double grasp")
    fail_on_double: bool = param(True, doc="report DOUBLE_GRASP (after dropping) instead of "
                                 "success")
    drop_jitter: float = param(0.02, doc="successive drops land this far from the bin's centre "
                               "in turn, so bricks heap instead of towering", unit="m")
    return_home: bool = param(True, doc="go home (out of the camera's view) at the end")
    opening: float | None = param(None, doc="gap between the fingers during the approach; null: "
                                  "fully open, or the opening of a Grasp target", unit="m")
    release_wait: float = param(RELEASE_WAIT, doc="seconds the open hand waits over the bin",
                                unit="s")
    transit_speed: float = param(0.5, doc="joint-space moves at this fraction of the joint "
                                 "velocity limits")
    carry: Literal["line", "joint"] = param(
        "line", doc="to the bin in a straight line, or in joint space (fewer IK solves, "
        "shorter; the hand stays high)")
    slow_height: float | None = param(None, doc="descend at `speed` down to this height above "
                                      "the grasp, then at `approach_speed`; null: the whole "
                                      "descent and lift at `approach_speed`", unit="m")


@dataclass(kw_only=True)
class PickDropPlan(Plan):
    """A top-down pick of one brick: its poses (grasp targets, m) and the hand's yaw."""

    brick: int
    color: str
    size: str
    yaw: float
    approach: np.ndarray  # (3,) above the brick
    grasp: np.ndarray  # (3,) where the fingers close
    lift: np.ndarray  # (3,) lifted before carrying
    expected_width: float  # one brick between the fingers (m)
    opening: float | None  # finger gap during the approach (m); None: fully open
    params: PickDropParams


@register_primitive("tabletop.pick_drop", params=PickDropParams, aliases=("panda.pick_drop",))
class PickDrop(ArmPrimitive):
    """Pick a brick top-down and drop it into the bin of its perceived label."""
    targets = ("grasp", "brick", "object", "region", "none")

    # Successive drop offsets (in units of ``drop_jitter``).
    _DROP_PATTERN: ClassVar[tuple[tuple[int, int], ...]] = (
        (0, 0), (1, 1), (-1, -1), (1, -1), (-1, 1), (1, 0), (-1, 0), (0, 1), (0, -1))

    def __init__(self) -> None:
        self._drops = 0

    def plan(self, belief: Any, target: Any, params: PickDropParams) -> PickDropPlan:
        grasp = target if isinstance(target, Grasp) else None
        opening = params.opening
        if grasp is not None:  # a grasp perception checked: its pose and opening
            brick = resolve_brick(belief, grasp.brick)
            xy = np.asarray(grasp.xy, dtype=float)
            yaw = float(grasp.yaw)
            grasp_z = float(grasp.tip_z) + PANDA_HAND.fingertip_below_target
            if opening is None:
                opening = float(grasp.opening)
        else:
            brick = resolve_brick(belief, target)
            xy = top_center(brick)
            yaw = float(brick.yaw)
            bottom = max(float(belief.table_z), float(brick.top_z) - BRICK_HEIGHT)
            grasp_z = bottom + params.finger_clearance + PANDA_HAND.fingertip_below_target
        table_z = float(belief.table_z)
        approach_z = max(float(brick.top_z) + params.approach_height,
                         table_z + MIN_APPROACH_HEIGHT)
        lift_z = max(table_z + params.lift_height, grasp_z + MIN_APPROACH_HEIGHT)
        return PickDropPlan(
            "tabletop.pick_drop", brick,
            brick=brick.id, color=brick.color, size=brick.size, yaw=yaw,
            approach=np.array([xy[0], xy[1], approach_z]),
            grasp=np.array([xy[0], xy[1], grasp_z]),
            lift=np.array([xy[0], xy[1], lift_z]),
            expected_width=BRICK_WIDTH, opening=opening, params=params)

    def execute(self, robot: Any, plan: PickDropPlan) -> Execution:
        o = plan.params
        sort_by = o.sort_by or getattr(robot, "sort_by", "color")
        label = plan.color if sort_by == "color" else plan.size
        bins = getattr(robot, "bins", {})
        if label not in bins:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"no bin for label {label!r}")
        ox, oy = self._DROP_PATTERN[self._drops % len(self._DROP_PATTERN)]
        self._drops += 1
        drop = np.asarray(bins[label], dtype=float) + o.drop_jitter * np.array([ox, oy, 0.0])
        # Check the whole pick before moving (the robot stays put when it fails).
        require_reachable(robot, [(f"brick {plan.brick}: {name} pose", pose, plan.yaw)
                                  for name, pose in (("approach", plan.approach),
                                                     ("grasp", plan.grasp),
                                                     ("lift", plan.lift))])
        sensed: dict[str, float] = {}
        yield from guarded(robot, self._pick_and_drop(robot, plan, drop, sensed), o.return_home,
                           open_on_failure=True)
        width = sensed["width"]
        double = width > o.double_ratio * plan.expected_width
        outcome = {"brick": plan.brick, "label": label, "color": plan.color, "size": plan.size,
                   "grasp_width": width, "double": double}
        if double and o.fail_on_double:
            raise PrimitiveFailure(
                FailureReason.DOUBLE_GRASP,
                f"brick {plan.brick}: gripper width {width * 1000:.1f} mm holds more than one "
                f"brick; dropped into bin {label!r}",
            )
        return outcome

    def _pick_and_drop(self, robot: ArmRobot, plan: PickDropPlan, drop: np.ndarray,
                       sensed: dict[str, float]) -> Iterator[None]:
        """Descend, close, lift, check the grasp, carry to the bin and release."""
        o, yaw = plan.params, plan.yaw
        yield from robot.open_gripper(plan.opening)
        yield from robot.transit_to(plan.approach, yaw, speed_scale=o.transit_speed)
        slow = o.slow_height
        above = plan.grasp + np.array([0.0, 0.0, slow if slow is not None else 0.0])
        if slow is not None and above[2] < plan.approach[2]:
            yield from robot.move_to(above, yaw, speed=o.speed)
        yield from robot.move_to(plan.grasp, yaw, speed=o.approach_speed)
        yield from robot.close_gripper(grasp=True)
        if slow is not None and above[2] < plan.lift[2]:
            yield from robot.move_to(above, yaw, speed=o.approach_speed)
            yield from robot.move_to(plan.lift, yaw, speed=o.speed)
        else:
            yield from robot.move_to(plan.lift, yaw, speed=o.approach_speed)
        sensed["width"] = width = float(robot.gripper_width())
        if width < o.empty_width:
            raise PrimitiveFailure(FailureReason.EMPTY_GRASP,
                                   f"brick {plan.brick}: gripper closed on nothing")
        yield from self._carry(robot, drop, plan)
        yield from robot.open_gripper()
        if o.release_wait > 0:
            yield from robot.wait(o.release_wait)

    def _carry(self, robot: ArmRobot, drop: np.ndarray, plan: PickDropPlan) -> Iterator[None]:
        """Move to the bin, failing with OBJECT_LOST when the fingers close on nothing."""
        o = plan.params
        if o.carry == "joint":
            for _ in robot.transit_to(drop, 0.0, speed_scale=o.transit_speed):
                self._check_held(robot, plan)
                yield
            self._check_held(robot, plan)
            return
        try:
            motion = robot.move_to(drop, 0.0, speed=o.speed)
            first = True
            for _ in motion:
                first = False
                self._check_held(robot, plan)
                yield
        except PrimitiveFailure as failure:
            if failure.reason != FailureReason.UNREACHABLE or not first:
                raise
            # No straight line to the bin: go there in joint space.
            for _ in robot.transit_to(drop, 0.0):
                self._check_held(robot, plan)
                yield
        self._check_held(robot, plan)

    @staticmethod
    def _check_held(robot: Any, plan: PickDropPlan) -> None:
        if robot.gripper_width() < plan.params.empty_width:
            raise PrimitiveFailure(FailureReason.OBJECT_LOST, f"brick {plan.brick} slipped "
                                   "out of the gripper on the way to the bin")
