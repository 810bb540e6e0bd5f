"""``panda.pick_drop``: pick one brick top-down and drop it into the bin of its label.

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

    {"brick": 3, "label": "red", "grasp_width": 0.0285, "double": False}
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, ClassVar

import numpy as np

from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_WIDTH
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.geometry.grasp import Grasp
from bt_clutter.params import Param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import (
    ArmPrimitive,
    guarded,
    options,
    require_reachable,
    resolve_brick,
    top_center,
)
from bt_clutter.registry import register_primitive

# Simulated seconds the open hand waits over the bin so the brick falls clear.
RELEASE_WAIT = 0.3
# The pre-grasp and the lift are at least this high above the table and the grasp (m).
MIN_APPROACH_HEIGHT = 0.08


@register_primitive("panda.pick_drop")
class PickDrop(ArmPrimitive):
    """Pick a brick top-down and drop it into the bin of its perceived label."""

    params: ClassVar[dict[str, Param]] = {
        "sort_by": Param(str, None, "'color' or 'size'; null: the robot's (the world's) setting",
                         choices=("color", "size")),
        "approach_height": Param(float, 0.10, "height above the brick top of the pre-grasp pose (m)"),
        "lift_height": Param(float, 0.15, "height above the table to lift to before carrying (m)"),
        "finger_clearance": Param(float, 0.004, "fingertips this far above the brick's bottom (m)"),
        "speed": Param(float, 0.30, "speed of free motions (m/s)"),
        "approach_speed": Param(float, 0.10, "speed of the descent and lift (m/s)"),
        "empty_width": Param(float, 0.008, "a sensed width below this after lifting is an empty grasp (m)"),
        "double_ratio": Param(float, 1.5, "a width above this many brick widths is a double grasp"),
        "fail_on_double": Param(bool, True, "report DOUBLE_GRASP (after dropping) instead of success"),
        "drop_jitter": Param(float, 0.02, "successive drops land this far (m) from the bin's "
                                          "centre in turn, so bricks heap instead of towering"),
        "return_home": Param(bool, True, "go home (out of the camera's view) at the end"),
        "opening": Param(float, None, "gap between the fingers during the approach (m); null: "
                                      "fully open, or the opening of a Grasp target"),
        "release_wait": Param(float, RELEASE_WAIT, "seconds the open hand waits over the bin"),
        "transit_speed": Param(float, 0.5, "joint-space moves at this fraction of the joint "
                                           "velocity limits"),
        "carry": Param(str, "line", "to the bin in a straight line, or in joint space "
                                    "(fewer IK solves, shorter; the hand stays high)",
                       choices=("line", "joint")),
        "slow_height": Param(float, None, "descend at `speed` down to this height above the "
                                          "grasp, then at `approach_speed` (m); null: the whole "
                                          "descent and lift at `approach_speed`"),
    }

    # Successive drop offsets (in units of ``drop_jitter``).
    _DROP_PATTERN: ClassVar[tuple[tuple[int, int], ...]] = (
        (0, 0), (1, 1), (-1, -1), (1, -1), (-1, 1), (1, 0), (-1, 0), (0, 1), (0, -1))

    def __init__(self) -> None:
        self._drops = 0

    def plan(self, belief: Any, target: Any = None, **params: Any) -> Plan:
        opts = options(self.params, params)
        grasp = target if isinstance(target, Grasp) else None
        if grasp is not None:  # a grasp perception checked: its pose and opening
            brick = resolve_brick(belief, grasp.brick)
            xy = np.asarray(grasp.xy, dtype=float)
            yaw = float(grasp.yaw)
            grasp_z = float(grasp.tip_z) + PANDA_HAND.fingertip_below_target
            if opts["opening"] is None:
                opts["opening"] = float(grasp.opening)
        else:
            brick = resolve_brick(belief, target)
            xy = top_center(brick)
            yaw = float(brick.yaw)
            bottom = max(float(belief.table_z), float(brick.top_z) - BRICK_HEIGHT)
            grasp_z = bottom + float(opts["finger_clearance"]) + PANDA_HAND.fingertip_below_target
        table_z = float(belief.table_z)
        approach_z = max(float(brick.top_z) + float(opts["approach_height"]),
                         table_z + MIN_APPROACH_HEIGHT)
        lift_z = max(table_z + float(opts["lift_height"]), grasp_z + MIN_APPROACH_HEIGHT)
        return Plan(
            "panda.pick_drop",
            brick,
            {
                "brick": brick.id,
                "color": brick.color,
                "size": brick.size,
                "sort_by": opts["sort_by"],
                "yaw": yaw,
                "approach": np.array([xy[0], xy[1], approach_z]),
                "grasp": np.array([xy[0], xy[1], grasp_z]),
                "lift": np.array([xy[0], xy[1], lift_z]),
                "expected_width": BRICK_WIDTH,
                **{k: opts[k] for k in ("speed", "approach_speed", "empty_width", "double_ratio",
                                        "fail_on_double", "return_home", "drop_jitter",
                                        "opening", "release_wait", "transit_speed",
                                        "slow_height", "carry")},
            },
        )

    def execute(self, robot: Any, plan: Plan) -> Execution:
        d = plan.data
        sort_by = d["sort_by"] or getattr(robot, "sort_by", "color")
        label = d["color"] if sort_by == "color" else d["size"]
        bins = getattr(robot, "bins", {})
        if label not in bins:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"no bin for label {label!r}")
        ox, oy = self._DROP_PATTERN[self._drops % len(self._DROP_PATTERN)]
        self._drops += 1
        drop = np.asarray(bins[label], dtype=float) + float(d["drop_jitter"]) * np.array([ox, oy, 0.0])
        # Check the whole pick before moving (the robot stays put when it fails).
        require_reachable(robot, [(f"brick {d['brick']}: {name} pose", d[name], d["yaw"])
                                  for name in ("approach", "grasp", "lift")])
        sensed: dict[str, float] = {}
        yield from guarded(robot, self._pick_and_drop(robot, d, drop, sensed), d["return_home"],
                           open_on_failure=True)
        width = sensed["width"]
        double = width > d["double_ratio"] * d["expected_width"]
        outcome = {"brick": d["brick"], "label": label, "grasp_width": width, "double": double}
        if double and d["fail_on_double"]:
            raise PrimitiveFailure(
                FailureReason.DOUBLE_GRASP,
                f"brick {d['brick']}: gripper width {width * 1000:.1f} mm holds more than one "
                f"brick; dropped into bin {label!r}",
            )
        return outcome

    def _pick_and_drop(self, robot: ArmRobot, d: dict[str, Any], drop: np.ndarray,
                       sensed: dict[str, float]) -> Iterator[None]:
        """Descend, close, lift, check the grasp, carry to the bin and release."""
        yaw = d["yaw"]
        yield from robot.open_gripper(d["opening"])
        yield from robot.transit_to(d["approach"], yaw, speed_scale=d["transit_speed"])
        slow = d["slow_height"]
        above = d["grasp"] + np.array([0.0, 0.0, slow if slow is not None else 0.0])
        if slow is not None and above[2] < d["approach"][2]:
            yield from robot.move_to(above, yaw, speed=d["speed"])
        yield from robot.move_to(d["grasp"], yaw, speed=d["approach_speed"])
        yield from robot.close_gripper(grasp=True)
        if slow is not None and above[2] < d["lift"][2]:
            yield from robot.move_to(above, yaw, speed=d["approach_speed"])
            yield from robot.move_to(d["lift"], yaw, speed=d["speed"])
        else:
            yield from robot.move_to(d["lift"], yaw, speed=d["approach_speed"])
        sensed["width"] = width = float(robot.gripper_width())
        if width < d["empty_width"]:
            raise PrimitiveFailure(FailureReason.EMPTY_GRASP,
                                   f"brick {d['brick']}: gripper closed on nothing")
        yield from self._carry(robot, drop, d, width)
        yield from robot.open_gripper()
        if d["release_wait"] > 0:
            yield from robot.wait(d["release_wait"])

    def _carry(self, robot: ArmRobot, drop: np.ndarray, d: dict[str, Any], width: float) -> Iterator[None]:
        """Move to the bin, failing with OBJECT_LOST when the fingers close on nothing."""
        if d.get("carry") == "joint":
            for _ in robot.transit_to(drop, 0.0, speed_scale=d["transit_speed"]):
                self._check_held(robot, d)
                yield
            self._check_held(robot, d)
            return
        try:
            motion = robot.move_to(drop, 0.0, speed=d["speed"])
            first = True
            for _ in motion:
                first = False
                self._check_held(robot, d)
                yield
        except PrimitiveFailure as failure:
            if failure.reason != FailureReason.UNREACHABLE or not first:
                raise
            # No straight line to the bin: go there in joint space.
            for _ in robot.transit_to(drop, 0.0):
                self._check_held(robot, d)
                yield
        self._check_held(robot, d)

    @staticmethod
    def _check_held(robot: Any, d: dict[str, Any]) -> None:
        if robot.gripper_width() < d["empty_width"]:
            raise PrimitiveFailure(FailureReason.OBJECT_LOST,
                                   f"brick {d['brick']} slipped out of the gripper on the way to the bin")


