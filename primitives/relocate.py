"""``panda.relocate``: front pick-and-place of one shelf object to a planned destination.

Thesis 3.4.1 (manipulation): "each move contains ... the point cloud to be
manipulated, its origin and destination pose, and the kind of action"; an
object the gripper can hold is picked up from the front and placed anywhere
in free space.

``plan`` (pure, on the :class:`~bt_clutter.beliefs.shelf.ShelfBelief`)
finds the move's object where the planner saw it (ids change between
observations), refuses one too wide for the gripper (``blocked``), and checks
on the belief that the open hand reaching for it, the object carried in to its
destination and the hand placing it meet no other object, and that the
destination is known-free space (``collision``).

``execute`` keeps the gripper axis along +X throughout, level (``approach="front"``)
where that hand reaches every pose and line of the motion, else pitched down
(``"front_pitched"``: deeper; ``collision`` when the pitched hand's housing, nearer
its fingers, would meet another perceived object):
it opens to the object's width plus a margin (the fingers fit between
neighbours), reaches in from in front of the shelf, closes, lifts the object
1.5 cm, pulls it out of the shelf, carries it sideways to in front of the
destination, pushes it in, lowers it, opens and pulls the hand out, then goes
home out of the camera's view. Every pose is checked for IK before the arm moves
(``unreachable`` with the arm still). Sensed failures: the fingers closing on
nothing (``empty_grasp``), the object falling out on the way (``dropped``).
Whether the object ended where planned is seen in the next observation
(the tree's ``move_landed``: ``slipped``). Outcome::

    {"object": 2, "kind": "pick", "destination": [0.55, -0.12], "grasp_width": 0.061}
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.shelf import FRONT_HAND, PITCHED_HAND, SHELF, FrontHand
from bt_clutter.geometry.shelf import OUTSIDE, grasp_rects
from bt_clutter.params import Param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import ArmPrimitive, options
from bt_clutter.primitives._shelf import (
    FrontGrasp,
    as_move,
    as_shelf_failure,
    carry,
    check_free,
    check_path,
    choose_approach,
    find_object,
    footprint_conflict,
    front_grasp,
    reach_in,
    require_front_reachable,
    require_shelf_belief,
    retreat_from_shelf,
)
from bt_clutter.registry import register_primitive

PARAMS: dict[str, Param] = {
    "speed": Param(float, 0.25, "speed of motions in front of the shelf (m/s)"),
    "approach_speed": Param(float, 0.08, "speed of motions inside the shelf (m/s)"),
    "lift": Param(float, 0.015, "the object is lifted this much to carry it (m)"),
    "empty_width": Param(float, 0.01, "a sensed width below this after closing: empty (m)"),
    "check_collisions": Param(bool, True, "refuse moves whose path meets another perceived object"),
    "max_width": Param(float, FRONT_HAND.max_grasp_width,
                       "widest box (perceived, across the fingers, m) to grasp: the opening "
                       "less a margin (a box turned about the vertical looks wider than it is)"),
    "return_home": Param(bool, True, "go home (out of the camera's view) at the end"),
}


def place_rects(obj_lo: np.ndarray, obj_hi: np.ndarray, dst: FrontGrasp,
                hand: FrontHand = FRONT_HAND) -> np.ndarray:
    """Footprints of the object carried in from the front and the hand placing it."""
    carried = np.array([[SHELF.front_x - OUTSIDE, obj_lo[1], obj_hi[0], obj_hi[1]]])
    return np.vstack([carried, grasp_rects(hand, SHELF.front_x, dst.x, dst.y, dst.width)])


def plan_pick_place(name: str, belief: ShelfBelief, obj: ObjectBox, dest_xy: np.ndarray,
                    opts: dict[str, Any]) -> Plan:
    """The plan of a front pick of ``obj`` and a place with its footprint centre at
    ``dest_xy`` (shared by relocate and replace)."""
    max_width = min(float(opts.get("max_width", FRONT_HAND.max_grasp_width)),
                    FRONT_HAND.max_opening)
    if obj.width > max_width:
        raise PrimitiveFailure(FailureReason.BLOCKED,
                               f"object {obj.id} is {obj.width * 1000:.0f} mm wide: too wide "
                               f"for the gripper (at most {max_width * 1000:.0f})")
    shift = np.array([dest_xy[0] - obj.center[0], dest_xy[1] - obj.center[1], 0.0])
    dlo, dhi = obj.lo + shift, obj.hi + shift
    src = front_grasp(obj.lo, obj.hi, belief.support_z)
    dst = front_grasp(dlo, dhi, belief.support_z)
    pitched = ""
    if opts["check_collisions"]:
        def paths(hand: FrontHand) -> None:
            check_path(belief, obj, grasp_rects(hand, SHELF.front_x, src.x, src.y, src.width),
                       f"the hand reaching for object {obj.id}")
            check_path(belief, obj, place_rects(dlo, dhi, dst, hand),
                       f"object {obj.id} carried to ({dest_xy[0]:.3f}, {dest_xy[1]:.3f})")

        paths(FRONT_HAND)
        pitched = footprint_conflict(lambda: paths(PITCHED_HAND))
        check_free(belief, (dlo[0], dlo[1], dhi[0], dhi[1]),
                   f"the destination ({dest_xy[0]:.3f}, {dest_xy[1]:.3f})")
    return Plan(name, obj, {"object": obj.id, "source": src, "destination": dst,
                            "dest_xy": [float(dest_xy[0]), float(dest_xy[1])],
                            "pitched_conflict": pitched, **opts})


def pick_lines(d: dict[str, Any]) -> list[tuple[list[np.ndarray], float]]:
    """The straight lines of a pick from its pre-grasp pose: in, then lift and pull out."""
    src: FrontGrasp = d["source"]
    lift = float(d["lift"])
    return [([src.point()], d["approach_speed"]),
            ([src.point(dz=lift), src.point(x=src.out_x, dz=lift)], d["approach_speed"])]


def place_lines(d: dict[str, Any], src: FrontGrasp,
                dst: FrontGrasp) -> list[tuple[list[np.ndarray], float]]:
    """The straight lines of a place after a pick: across, in, down, and (after letting go)
    the hand back out."""
    lift = float(d["lift"])
    return [([dst.point(x=src.out_x, dz=lift)], d["speed"]),
            ([dst.point(dz=lift), dst.point(dz=0.002)], d["approach_speed"]),
            ([dst.point(x=dst.outside_x)], d["approach_speed"])]


def check_lines(robot: ArmRobot, start: np.ndarray,
                lines: list[tuple[list[np.ndarray], float]], approach: str) -> None:
    """Every line of the motion planned from ``start`` before the arm moves."""
    robot.check_lines(start, [(w, 0.0) for w, _ in lines], approach=approach)


def pick_place_approach(robot: ArmRobot, d: dict[str, Any],
                        poses: list[tuple[str, np.ndarray, float]], start: np.ndarray,
                        lines: list[tuple[list[np.ndarray], float]]) -> str:
    """The hand a pick-and-place runs with (level, else pitched: ``choose_approach``), its
    every pose and line checked before the arm moves; the whole motion keeps it, so a
    held object stays upright."""
    def check(approach: str) -> None:
        require_front_reachable(robot, poses, approach)
        check_lines(robot, start, lines, approach)

    return choose_approach(check, str(d.get("pitched_conflict", "")))


def pick_motion(robot: ArmRobot, d: dict[str, Any]) -> Execution:
    """Open, reach in, close, lift and pull the object out of the shelf (in front of it)."""
    src: FrontGrasp = d["source"]
    (inside, slow), (out, _) = pick_lines(d)
    yield from robot.open_gripper(min(src.width + FRONT_HAND.open_margin, FRONT_HAND.max_opening))
    yield from reach_in(robot, src.point(x=src.outside_x), inside[0], 0.0, slow, d["approach"])
    yield from robot.close_gripper(grasp=True)
    width = float(robot.gripper_width())
    if width < d["empty_width"]:
        raise PrimitiveFailure(FailureReason.EMPTY_GRASP,
                               f"object {d['object']}: the gripper closed on nothing")
    yield from carry(robot, robot.move_through(out, 0.0, d["approach_speed"],
                                               approach=d["approach"]),
                     d["empty_width"], f"object {d['object']}")
    return width


def place_motion(robot: ArmRobot, d: dict[str, Any], src: FrontGrasp,
                 dst: FrontGrasp) -> Execution:
    """Carry the held object (pulled out at ``src.out_x``) to in front of ``dst``, push it
    in, set it down, let go and pull the hand out."""
    what = f"object {d['object']}"
    (across, fast), (down, slow), (back, _) = place_lines(d, src, dst)
    yield from carry(robot, robot.move_through(across, 0.0, fast, approach=d["approach"]),
                     d["empty_width"], what)
    yield from carry(robot, robot.move_through(down, 0.0, slow, approach=d["approach"]),
                     d["empty_width"], what)
    yield from robot.open_gripper(min(dst.width + FRONT_HAND.open_margin, FRONT_HAND.max_opening))
    yield from robot.wait(0.2)
    yield from robot.move_through(back, 0.0, slow, approach=d["approach"])


def pick_place_poses(d: dict[str, Any]) -> list[tuple[str, np.ndarray, float]]:
    src: FrontGrasp = d["source"]
    dst: FrontGrasp = d["destination"]
    lift = float(d["lift"])
    return [("the pre-grasp pose", src.point(x=src.outside_x), 0.0),
            ("the grasp", src.point(), 0.0),
            ("the pulled-out pose", src.point(x=src.out_x, dz=lift), 0.0),
            ("the pose in front of the destination", dst.point(x=src.out_x, dz=lift), 0.0),
            ("the place", dst.point(dz=lift), 0.0),
            ("the retreat", dst.point(x=dst.outside_x), 0.0)]


@register_primitive("panda.relocate")
class Relocate(ArmPrimitive):
    """Pick a shelf object from the front and place it at the move's destination."""

    params: ClassVar[dict[str, Param]] = PARAMS

    def plan(self, belief: Any, target: Any, **params: Any) -> Plan:
        opts = options(self.params, params)
        belief = require_shelf_belief(belief)
        move = as_move(target)
        obj = find_object(belief, move.source_lo, move.source_hi)
        dest = (np.asarray(move.dest_lo[:2]) + np.asarray(move.dest_hi[:2])) / 2.0
        return plan_pick_place("panda.relocate", belief, obj, dest, opts)

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        d = plan.data
        src: FrontGrasp = d["source"]
        d = {**d, "approach": pick_place_approach(
            robot, d, pick_place_poses(d), src.point(x=src.outside_x),
            pick_lines(d) + place_lines(d, src, d["destination"]))}
        try:
            width = yield from pick_motion(robot, d)
            yield from place_motion(robot, d, d["source"], d["destination"])
        except PrimitiveFailure as failure:
            yield from retreat_from_shelf(robot, approach=d["approach"])
            raise as_shelf_failure(failure) from None
        if d["return_home"]:
            yield from robot.go_home()
        return {"object": d["object"], "kind": "pick", "destination": d["dest_xy"],
                "grasp_width": width}
