"""The front pick-and-place the shelf's relocate, remove and replace share: parameters,
plan, belief-side checks, and the motions (pick, carry, place, retreat on failure).

Everything that decides reads the :class:`~bt_clutter.beliefs.shelf.ShelfBelief`;
the motions go through the Robot protocol with the front hand (:mod:`._shelf`).
One motion (:func:`pick_and_place`): open to the object's width plus a margin,
reach in, close, lift, pull out, carry across to in front of the destination,
push in, lower, open and pull the hand out; every pose and line is checked
before the arm moves, with the level hand where it reaches, else the pitched one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.shelf import FRONT_HAND, PITCHED_HAND, SHELF, FrontHand
from bt_clutter.geometry.shelf import OUTSIDE, grasp_rects
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._shelf import (
    FrontGrasp,
    as_shelf_failure,
    carry,
    check_free,
    choose_approach,
    clear_hand,
    front_grasp,
    path_conflicts,
    reach_in,
    require_front_reachable,
    retreat_from_shelf,
)

# A straight-line motion: its waypoints and speed (m/s).
Lines = list[tuple[list[np.ndarray], float]]
Poses = list[tuple[str, np.ndarray, float]]


@dataclass(frozen=True)
class PickPlaceParams:
    """Parameters of the shelf's front pick-and-places (relocate, remove, replace)."""

    speed: float = param(0.25, doc="speed of motions in front of the shelf", unit="m/s")
    approach_speed: float = param(0.08, doc="speed of motions inside the shelf", unit="m/s")
    lift: float = param(0.015, doc="the object is lifted this much to carry it", unit="m")
    empty_width: float = param(0.01, doc="a sensed width below this after closing: empty",
                               unit="m")
    check_collisions: bool = param(True, doc="refuse moves whose path meets another perceived "
                                   "object")
    max_width: float = param(FRONT_HAND.max_grasp_width, doc="widest box (perceived, across "
                             "the fingers) to grasp: the opening less a margin (a box turned "
                             "about the vertical looks wider than it is)", unit="m")
    return_home: bool = param(True, doc="go home (out of the camera's view) at the end")


@dataclass(kw_only=True)
class PickPlacePlan(Plan):
    """A front pick of one object and a place: both grasps and the destination."""

    object: int | None  # the belief's id of the object (None: one on the tray)
    source: FrontGrasp
    destination: FrontGrasp
    dest_xy: list[float]  # the footprint's centre at the destination
    pitched_conflict: str  # why the pitched hand would collide ('' if it would not)
    params: PickPlaceParams
    approach: str = ""  # the planned move's hand ('' the level one where it reaches)
    conflicts: dict[str, str] = field(default_factory=dict)  # per hand, why it would collide


P = TypeVar("P", bound=PickPlacePlan)


def place_rects(obj_lo: np.ndarray, obj_hi: np.ndarray, dst: FrontGrasp,
                hand: FrontHand = FRONT_HAND) -> np.ndarray:
    """Footprints of the object carried in from the front and the hand placing it."""
    carried = np.array([[SHELF.front_x - OUTSIDE, obj_lo[1], obj_hi[0], obj_hi[1]]])
    return np.vstack([carried, grasp_rects(hand, SHELF.front_x, dst.x, dst.y, dst.width)])


def max_width(params: PickPlaceParams) -> float:
    """The widest box planned as a grasp (m)."""
    return min(params.max_width, FRONT_HAND.max_opening)


def plan_pick_place(name: str, belief: ShelfBelief, obj: ObjectBox, dest_xy: np.ndarray,
                    params: PickPlaceParams, plan_type: type[P], check_collisions: bool = True,
                    approach: str = "", **extra: Any) -> P:
    """The plan (a ``plan_type``, with ``extra`` fields) of a front pick of ``obj`` and a
    place with its footprint centre at ``dest_xy``, with the hand ``approach`` (a planned
    move's; '' the level one where it reaches): its path checked on the belief by the
    planner's own :func:`~bt_clutter.geometry.shelf_moves.move_path`;
    ``check_collisions=False`` leaves the belief-side path checks to the caller."""
    widest = max_width(params)
    if obj.width > widest:
        raise PrimitiveFailure(FailureReason.BLOCKED,
                               f"object {obj.id} is {obj.width * 1000:.0f} mm wide: too wide "
                               f"for the gripper (at most {widest * 1000:.0f})")
    shift = np.array([dest_xy[0] - obj.center[0], dest_xy[1] - obj.center[1], 0.0])
    dlo, dhi = obj.lo + shift, obj.hi + shift
    src = front_grasp(obj.lo, obj.hi, belief.support_z)
    dst = front_grasp(dlo, dhi, belief.support_z)
    conflicts: dict[str, str] = {}
    if params.check_collisions and check_collisions:
        conflicts = path_conflicts("pick", belief, obj, obj.lo, obj.hi, dlo, dhi)
        approach = clear_hand(conflicts, approach)
        check_free(belief, (dlo[0], dlo[1], dhi[0], dhi[1]),
                   f"the destination ({dest_xy[0]:.3f}, {dest_xy[1]:.3f})")
    fields: dict[str, Any] = {"pitched_conflict": conflicts.get(PITCHED_HAND.approach, ""),
                              "approach": approach, "conflicts": conflicts, **extra}
    return plan_type(name, obj, object=obj.id, source=src, destination=dst,
                     dest_xy=[float(dest_xy[0]), float(dest_xy[1])], params=params, **fields)


def pick_lines(plan: PickPlacePlan) -> Lines:
    """The straight lines of a pick from its pre-grasp pose: in, then lift and pull out."""
    src, o = plan.source, plan.params
    return [([src.point()], o.approach_speed),
            ([src.point(dz=o.lift), src.point(x=src.out_x, dz=o.lift)], o.approach_speed)]


def place_lines(plan: PickPlacePlan, src: FrontGrasp, dst: FrontGrasp) -> Lines:
    """The straight lines of a place after a pick: across, in, down, and (after letting go)
    the hand back out."""
    o = plan.params
    return [([dst.point(x=src.out_x, dz=o.lift)], o.speed),
            ([dst.point(dz=o.lift), dst.point(dz=0.002)], o.approach_speed),
            ([dst.point(x=dst.outside_x)], o.approach_speed)]


def pick_place_poses(plan: PickPlacePlan) -> Poses:
    """Every pose of a pick at the source and a place at the destination."""
    src, dst, lift = plan.source, plan.destination, plan.params.lift
    return [("the pre-grasp pose", src.point(x=src.outside_x), 0.0),
            ("the grasp", src.point(), 0.0),
            ("the pulled-out pose", src.point(x=src.out_x, dz=lift), 0.0),
            ("the pose in front of the destination", dst.point(x=src.out_x, dz=lift), 0.0),
            ("the place", dst.point(dz=lift), 0.0),
            ("the retreat", dst.point(x=dst.outside_x), 0.0)]


def pick_place_approach(robot: ArmRobot, plan: PickPlacePlan, poses: Poses, start: np.ndarray,
                        lines: Lines) -> str:
    """The hand a pick-and-place runs with (level, else pitched: ``choose_approach``), its
    every pose and line checked before the arm moves; the whole motion keeps it, so a
    held object stays upright."""
    def check(approach: str) -> None:
        require_front_reachable(robot, poses, approach)
        robot.check_lines(start, [(w, 0.0) for w, _ in lines], approach=approach)

    return choose_approach(check, plan.conflicts or plan.pitched_conflict, plan.approach)


def pick_motion(robot: ArmRobot, plan: PickPlacePlan, approach: str) -> Execution:
    """Open, reach in, close, lift and pull the object out of the shelf (in front of it);
    returns the sensed grasp width."""
    src, o = plan.source, plan.params
    (inside, slow), (out, _) = pick_lines(plan)
    yield from robot.open_gripper(min(src.width + FRONT_HAND.open_margin, FRONT_HAND.max_opening))
    yield from reach_in(robot, src.point(x=src.outside_x), inside[0], 0.0, slow, approach)
    yield from robot.close_gripper(grasp=True)
    width = float(robot.gripper_width())
    if width < o.empty_width:
        raise PrimitiveFailure(FailureReason.EMPTY_GRASP,
                               f"object {plan.object}: the gripper closed on nothing")
    yield from carry(robot, robot.move_through(out, 0.0, o.approach_speed, approach=approach),
                     o.empty_width, f"object {plan.object}")
    return width


def place_motion(robot: ArmRobot, plan: PickPlacePlan, src: FrontGrasp, dst: FrontGrasp,
                 approach: str) -> Execution:
    """Carry the held object (pulled out at ``src.out_x``) to in front of ``dst``, push it
    in, set it down, let go and pull the hand out."""
    what, empty = f"object {plan.object}", plan.params.empty_width
    (across, fast), (down, slow), (back, _) = place_lines(plan, src, dst)
    yield from carry(robot, robot.move_through(across, 0.0, fast, approach=approach), empty, what)
    yield from carry(robot, robot.move_through(down, 0.0, slow, approach=approach), empty, what)
    yield from robot.open_gripper(min(dst.width + FRONT_HAND.open_margin, FRONT_HAND.max_opening))
    yield from robot.wait(0.2)
    yield from robot.move_through(back, 0.0, slow, approach=approach)


def pick_and_place(robot: ArmRobot, plan: PickPlacePlan, poses: Poses, carried: FrontGrasp,
                   dst: FrontGrasp, approach: str | None = None) -> Execution:
    """The whole motion: checked (``poses`` and every line; ``approach`` given: checked
    already), pick, place at ``dst`` from ``carried`` (the grasp as pulled out); on a
    failure, retreat out of the shelf and raise it as the shelf's failure. Returns the
    sensed grasp width."""
    src = plan.source
    if approach is None:
        approach = pick_place_approach(robot, plan, poses, src.point(x=src.outside_x),
                                       pick_lines(plan) + place_lines(plan, carried, dst))
    try:
        width = yield from pick_motion(robot, plan, approach)
        yield from place_motion(robot, plan, carried, dst, approach)
    except PrimitiveFailure as failure:
        yield from retreat_from_shelf(robot, approach=approach)
        raise as_shelf_failure(failure) from None
    result: float = width
    return result


def carried_to(src: FrontGrasp, dst: FrontGrasp) -> FrontGrasp:
    """The grasp ``src`` as carried across in front of ``dst`` (pulled out to its
    ``outside_x``): between the tray and the shelf, the held object stays clear of both."""
    return FrontGrasp(src.x, src.y, src.z, src.width, src.outside_x, dst.outside_x)
