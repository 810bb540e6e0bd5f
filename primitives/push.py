"""``shelf_search.push``: slide a shelf object sideways into neighbouring free space.

Thesis 3.4.1: an object too big to grasp is pushed to "the neighbouring free
space"; depending on the direction of displacement, waypoints are generated
for the hand, displacing the object. The hand keeps its axis horizontal (or, where
only that reaches, pitched down 20 deg: ``approach="front_pitched"``) and turns a
quarter about it (``approach="front"``, ``yaw=pi/2``): edge-on it is
only a few centimetres thick across Y, so it fits beside the object. It enters
from the front beside the object, on the side away from the destination, at a
height where its housing clears the support and its fingers stay below the
object's top, and slides along Y until the object has moved by the planned
distance; then it backs off, pulls out and goes home.

``plan`` takes a move: a planned push (its destination), or a pick-and-place
that failed (the tree's fallback): then the object is pushed sideways towards
the pick's destination as far as known-free space allows (at most
``max_push``), or the other way when that side is blocked; ``blocked`` when
neither is free or the object is too short to push. The path of the hand, the
swept strip and the object's new footprint are checked on the belief
(``collision``, walls included); every pose is checked for IK before moving
(``unreachable``). Outcome::

    {"object": 0, "kind": "push", "destination": [0.47, 0.12], "distance": 0.09}
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.shelf import FRONT_HAND, PITCHED_HAND, SHELF, FrontHand
from bt_clutter.geometry.shelf import FreeMap, PushPose, push_front, push_pose, push_rects
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.primitives._shelf import (
    OUTSIDE_MARGIN,
    as_move,
    as_shelf_failure,
    check_path,
    choose_approach,
    find_object,
    footprint_conflict,
    require_front_reachable,
    require_shelf_belief,
    retreat_from_shelf,
)
from bt_clutter.registry import register_primitive

EDGE_ON = np.pi / 2  # the hand turned a quarter about its axis: thin across Y
# The pushing fingers stay this far below the object's top (m).
BELOW_TOP = 0.02


def push_strip(obj: ObjectBox, dy: float, clearance: float) -> tuple[float, float, float, float]:
    """The footprint the object newly covers while pushed by ``dy`` (plus clearance)."""
    if dy > 0:
        return (obj.lo[0] - clearance, obj.hi[1], obj.hi[0] + clearance, obj.hi[1] + dy + clearance)
    return (obj.lo[0] - clearance, obj.lo[1] + dy - clearance, obj.hi[0] + clearance, obj.lo[1])


def feasible_push(belief: ShelfBelief, obj: ObjectBox, dy: float, clearance: float) -> bool:
    """Whether pushing ``obj`` by ``dy`` keeps to known-free space and meets nothing."""
    if belief.voxels is None:
        return False
    strip = np.array([push_strip(obj, dy, clearance)])
    if not FreeMap(belief.voxels).free(push_front(strip, obj, dy, belief.voxels.grid.size))[0]:
        return False
    try:
        check_path(belief, obj, strip, "the pushed object")
    except PrimitiveFailure:
        return False
    pose = push_pose(obj.lo, obj.hi, dy, FRONT_HAND, support_z=belief.support_z)
    try:
        check_path(belief, obj, push_rects(FRONT_HAND, SHELF.front_x, pose.x_tip, pose.y_start,
                                           pose.y_end), "the push")
    except PrimitiveFailure:
        return False
    return True


def fallback_push(belief: ShelfBelief, obj: ObjectBox, toward: float,
                  params: PushParams) -> float:
    """The longest feasible sideways push towards ``toward`` (a y), else the other way."""
    step = 0.01
    first = 1.0 if toward >= obj.center[1] else -1.0
    for sign in (first, -first):
        wanted = abs(toward - obj.center[1]) if sign == first else params.max_push
        longest = min(params.max_push, max(wanted, params.min_push))
        for mag in np.arange(longest, params.min_push - 1e-9, -step):
            if feasible_push(belief, obj, sign * float(mag), params.clearance):
                return sign * float(mag)
    raise PrimitiveFailure(FailureReason.BLOCKED,
                           f"object {obj.id}: no free space beside it to push it into")


@dataclass(frozen=True)
class PushParams:
    """Parameters of ``shelf_search.push``."""

    speed: float = param(0.25, doc="speed of motions in front of the shelf", unit="m/s")
    approach_speed: float = param(0.08, doc="speed of the hand entering the shelf", unit="m/s")
    push_speed: float = param(0.04, doc="speed of the push itself", unit="m/s")
    min_push: float = param(0.04, doc="shortest fallback push", unit="m")
    max_push: float = param(0.15, doc="longest fallback push", unit="m")
    clearance: float = param(0.01, doc="free space kept around the pushed object", unit="m")
    back_off: float = param(0.01, doc="the hand backs off this far after pushing", unit="m")
    check_collisions: bool = param(True, doc="refuse pushes whose path meets another object")
    return_home: bool = param(True, doc="go home (out of the camera's view) at the end")


@dataclass(kw_only=True)
class PushPlan(Plan):
    """A sideways push of one object, with either front hand (execute takes the level one
    where it reaches)."""

    object: int
    hands: dict[str, tuple[PushPose, float]]  # approach -> the push and the hand's height
    pose: PushPose  # the level hand's push
    pitched_conflict: str  # why the pitched hand would collide ('' if it would not)
    destination: list[float]  # the object's footprint centre after the push
    params: PushParams
    approach: str = ""  # the planned push's hand ('' the level one where it reaches)
    conflicts: dict[str, str] = field(default_factory=dict)  # per hand, why it would collide


@register_primitive("shelf_search.push", params=PushParams, aliases=("panda.push",))
class Push(ArmPrimitive):
    """Push a shelf object sideways with the edge-on hand (planned push or fallback)."""

    targets = ("move",)

    def plan(self, belief: Any, target: Any, params: PushParams) -> PushPlan:
        belief = require_shelf_belief(belief)
        move = as_move(target)
        obj = find_object(belief, move.source_lo, move.source_hi)
        dest_y = (move.dest_lo[1] + move.dest_hi[1]) / 2.0
        if move.kind == "push":
            dy = float(dest_y - obj.center[1])
        else:
            dy = fallback_push(belief, obj, float(dest_y), params)
        height = float(obj.hi[2] - belief.support_z)
        if height - BELOW_TOP < max(FRONT_HAND.push_height, PITCHED_HAND.push_height):
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"object {obj.id} is {height * 100:.0f} cm tall: too short to "
                                   "push with the hand edge-on")
        # The push with either hand (execute takes the level one where it reaches).
        hands: dict[str, tuple[PushPose, float]] = {}
        for hand in (FRONT_HAND, PITCHED_HAND):
            hands[hand.approach] = (push_pose(obj.lo, obj.hi, dy, hand, support_z=belief.support_z),
                                    belief.support_z + hand.push_height)
        conflicts: dict[str, str] = {}
        approach = move.approach if move.kind == "push" else ""
        if params.check_collisions:
            def path(hand: FrontHand) -> None:
                pose = hands[hand.approach][0]
                check_path(belief, obj, push_rects(hand, SHELF.front_x, pose.x_tip,
                                                   pose.y_start, pose.y_end),
                           f"the hand pushing object {obj.id}")

            # The planned push's hand must be clear (the level one when none is planned).
            planned = PITCHED_HAND if approach == PITCHED_HAND.approach else FRONT_HAND
            path(planned)
            for other in (FRONT_HAND, PITCHED_HAND):
                conflicts[other.approach] = footprint_conflict(partial(path, other))
        pitched = conflicts.get(PITCHED_HAND.approach, "")
        dest = [float(obj.center[0]), float(obj.center[1] + dy)]
        return PushPlan("shelf_search.push", obj, object=obj.id, hands=hands,
                        pose=hands[FRONT_HAND.approach][0], pitched_conflict=pitched,
                        destination=dest, params=params, approach=approach,
                        conflicts=conflicts)

    def execute(self, robot: ArmRobot, plan: PushPlan) -> Execution:
        o = plan.params

        def waypoints(approach: str) -> tuple[PushPose, list[np.ndarray]]:
            pose, z = plan.hands[approach]
            outside = np.array([SHELF.front_x - OUTSIDE_MARGIN, pose.y_start, z])
            enter = np.array([pose.x_tip, pose.y_start, z])
            end = np.array([pose.x_tip, pose.y_end, z])
            back = end - np.array([0.0, np.sign(pose.dy) * o.back_off, 0.0])
            out = np.array([SHELF.front_x - OUTSIDE_MARGIN, back[1], z])
            return pose, [outside, enter, end, back, out]

        def check(approach: str) -> None:
            _, (outside, enter, end, back, out) = waypoints(approach)
            require_front_reachable(robot, [("the pre-push pose", outside, EDGE_ON),
                                            ("the push start", enter, EDGE_ON),
                                            ("the push end", end, EDGE_ON),
                                            ("the retreat", out, EDGE_ON)], approach)
            robot.check_lines(outside, [([enter], EDGE_ON), ([end], EDGE_ON),
                                        ([back, out], EDGE_ON)], approach=approach)

        approach = choose_approach(check, plan.conflicts or plan.pitched_conflict, plan.approach)
        pose, (outside, enter, end, back, out) = waypoints(approach)
        try:
            yield from robot.close_gripper(grasp=False)
            yield from robot.transit_to(outside, EDGE_ON, approach=approach)
            yield from robot.move_to(enter, EDGE_ON, o.approach_speed, approach=approach)
            yield from robot.move_to(end, EDGE_ON, o.push_speed, approach=approach)
            yield from robot.move_through([back, out], EDGE_ON, o.approach_speed,
                                          approach=approach)
        except PrimitiveFailure as failure:
            yield from retreat_from_shelf(robot, EDGE_ON, approach)
            raise as_shelf_failure(failure) from None
        if o.return_home:
            yield from robot.open_gripper()
            yield from robot.go_home()
        return {"object": plan.object, "kind": "push", "destination": plan.destination,
                "distance": abs(pose.dy)}
