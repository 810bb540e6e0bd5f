"""``shelf_search.remove``: take a shelf object out to the holding tray (``shelf_search.replace`` puts it back).

The contextual object search (thesis chapter 4) removes objects from the
shelf to look behind them and puts them back later. Here both are front
pick-and-places (the same motions as ``shelf_search.relocate``, :mod:`._pick_place`) between the shelf and
the holding tray in front of the shelf's -Y side
(:data:`bt_clutter.domain.shelf.TRAY`, known a priori, like the bins of the
sorting task).

``remove`` takes a move (its source box), an object id of the belief, or an
:class:`~bt_clutter.beliefs.shelf.ObjectBox`; it puts the object on the
farthest free tray slot from the robot (the hand comes in along +X: a place
behind an occupied slot would sweep its object off) and returns what it removed, which is also the target
``replace`` takes back::

    {"object": 1, "tray_slot": 0, "size": [0.05, 0.065, 0.17], "from": [0.55, -0.17]}

``replace`` takes such a record and stands the object on a free shelf pose:
the record's ``destination`` ``[x, y]`` if given, else the free place nearest
to where it came from (``from``) whose footprint is known-free and whose path
from the front meets nothing (searched on a 1 cm lattice of the planning box).
The camera does not see the tray: which slots hold what is the primitives'
own record (a robot knows what it put down), kept per primitive instance and
shared between the two through the records.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from bt_clutter.beliefs.shelf import Move, ObjectBox, ShelfBelief
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.shelf import PITCHED_HAND, TRAY
from bt_clutter.geometry.shelf import FreeMap, across_width, box_rects, rects_overlap
from bt_clutter.geometry.shelf_moves import HANDS, usable_tray_slots
from bt_clutter.primitive import Execution, FailureReason, PrimitiveFailure
from bt_clutter.primitives._angled import ANGLED, angled_hand_for, angled_remove
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.primitives._pick_place import (
    PickPlaceParams,
    PickPlacePlan,
    carried_to,
    max_width,
    pick_and_place,
    pick_lines,
    pick_place_approach,
    pick_place_poses,
    place_lines,
    place_rects,
    plan_pick_place,
)
from bt_clutter.primitives._shelf import (
    FrontGrasp,
    across_cap,
    clear_hand,
    find_object,
    front_grasp,
    label,
    object_reference,
    path_conflicts,
    require_shelf_belief,
)
from bt_clutter.registry import register_primitive

# Objects on the tray: slot -> record. Shared by every remove/replace instance of a run
# through the world's robot (one tray per robot).
_TRAY_ATTR = "shelf_tray"


def tray_contents(robot: Any) -> dict[int, dict[str, Any]]:
    """What the robot put on the tray: slot -> the record remove returned."""
    if robot is None:
        return {}
    tray = getattr(robot, _TRAY_ATTR, None)
    if tray is None:
        tray = {}
        setattr(robot, _TRAY_ATTR, tray)
    return tray


def resolve_object(belief: ShelfBelief, target: Any) -> ObjectBox:
    """The object a remove names: a move, a move's dict, an object id, an ObjectBox or a
    reference (``{object: target}``, ``{object: ID}``: :func:`object_reference`)."""
    named = object_reference(belief, target)
    if named is not None:
        return named
    if isinstance(target, ObjectBox):
        if target.is_target:
            if belief.target is None:
                raise PrimitiveFailure(FailureReason.NO_TARGET, "the target is not seen")
            return belief.target
        return find_object(belief, target.lo, target.hi)
    if isinstance(target, int | np.integer) and not isinstance(target, bool):
        try:
            return belief.object(int(target))
        except KeyError:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"no object {target} in the belief") from None
    if isinstance(target, dict) and "source" in target:
        target = Move.from_dict({"object": -1, "kind": "pick", "destination": target["source"],
                                 **target})
    if isinstance(target, Move):
        return find_object(belief, target.source_lo, target.source_hi)
    raise PrimitiveFailure(FailureReason.NO_TARGET,
                           "remove needs a move, an object or {object: target}, got "
                           f"{type(target).__name__}")


# The hand waits and retreats this far in front of an object on the tray (m).
TRAY_RETREAT = TRAY.retreat


def tray_grasp(slot: int, size: np.ndarray) -> FrontGrasp:
    """The front grasp of an object of ``size`` standing on tray slot ``slot``."""
    x, y = TRAY.slot_xy(slot)
    lo = np.array([x - size[0] / 2.0, y - size[1] / 2.0, TRAY.top_z])
    hi = np.array([x + size[0] / 2.0, y + size[1] / 2.0, TRAY.top_z + size[2]])
    g = front_grasp(lo, hi, TRAY.top_z)
    # "Pulled out" means just in front of the tray; the hand waits and retreats further
    # back, where folding the arm home from the pitched front pose keeps it clear of what
    # stands on the tray (from 3 cm in front the fold sweeps the hand through it).
    return FrontGrasp(g.x, g.y, g.z, g.width, float(lo[0]) - TRAY_RETREAT, float(lo[0]) - 0.03)


def free_place(belief: ShelfBelief, size: np.ndarray, near: np.ndarray,
               clearance: float = 0.006) -> np.ndarray:
    """The known-free shelf place nearest ``near`` for a footprint of ``size`` that the
    hand can put it on from the front (no other box in the way)."""
    if belief.voxels is None:
        raise PrimitiveFailure(FailureReason.BLOCKED, "no voxel belief to find free space in")
    fm = FreeMap(belief.voxels)
    step = 0.01
    half = size[:2] / 2.0
    xs = np.arange(belief.box_lo[0] + half[0] + clearance, belief.box_hi[0] - half[0] - clearance,
                   step)
    ys = np.arange(belief.box_lo[1] + half[1] + clearance, belief.box_hi[1] - half[1] - clearance,
                   step)
    if len(xs) == 0 or len(ys) == 0:
        raise PrimitiveFailure(FailureReason.BLOCKED, "the object does not fit on the shelf")
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    cx, cy = gx.ravel(), gy.ravel()
    rect = np.stack([cx - half[0] - clearance, cy - half[1] - clearance,
                     cx + half[0] + clearance, cy + half[1] + clearance], axis=1)
    order = np.argsort(np.hypot(cx - near[0], cy - near[1]), kind="stable")
    ok = fm.free(rect)
    others = box_rects(np.array([o.lo for o in belief.objects]).reshape(-1, 3),
                       np.array([o.hi for o in belief.objects]).reshape(-1, 3))
    for k in order[ok[order]]:
        lo = np.array([cx[k] - half[0], cy[k] - half[1], belief.support_z])
        hi = np.array([cx[k] + half[0], cy[k] + half[1], belief.support_z + size[2]])
        g = front_grasp(lo, hi, belief.support_z)
        rects = place_rects(lo, hi, g)
        if len(others) == 0 or not rects_overlap(rects, others).any():
            return np.array([cx[k], cy[k]])
    raise PrimitiveFailure(FailureReason.BLOCKED, "no free place on the shelf to put it back")


@dataclass(kw_only=True)
class RemovePlan(PickPlacePlan):
    """A pick to the tray: the tray slot is chosen when executing (the tray is the robot's
    record); ``destination`` is the object's own place."""

    size: np.ndarray  # (3,) depth, width, height above the support (m)
    across: float = 0.0  # its extent across the angled hand's fingers (m)
    from_xy: list[float]  # where it stood: the record's ``from``
    slot: int = -1  # the planned move's tray slot (-1: the farthest usable one)


def planned_move(target: Any) -> Move | None:
    """The planned move a remove's target is (its hand and tray slot), or None."""
    if isinstance(target, Move):
        return target
    if isinstance(target, dict) and {"source", "destination", "kind"} <= target.keys():
        try:
            return Move.from_dict({"object": -1, **target})
        except (KeyError, TypeError, ValueError):
            return None
    return None


@register_primitive("shelf_search.remove", params=PickPlaceParams, aliases=("panda.remove",))
class Remove(ArmPrimitive):
    """Take a shelf object out to the farthest free slot of the holding tray."""

    targets = ("move", "object", "target")

    def plan(self, belief: Any, target: Any, params: PickPlaceParams) -> RemovePlan:
        belief = require_shelf_belief(belief)
        obj = resolve_object(belief, target)
        move = planned_move(target)
        approach = move.approach if move is not None else ""
        slot = move.tray_slot if move is not None else -1
        if obj.width > max_width(params):
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"{label(obj)} is too wide for the gripper")
        conflicts: dict[str, str] = {}
        if params.check_collisions:  # only the reach: the tray is no shelf place
            # The planner's own path check (move_path): the hand reaching in and pulling
            # the object out; a planned move's hand must be clear (else the level one).
            conflicts = path_conflicts("remove", belief, obj, obj.lo, obj.hi,
                                       tray_slot=max(slot, 0))
            side = angled_hand_for(float(obj.center[1])).approach
            if not approach and all(conflicts.get(h.approach) for h in HANDS) and (
                    not conflicts.get(side)):
                approach = side  # an outer column's second row: only angled it is clear
            approach = clear_hand(conflicts, approach)
        size = obj.hi - obj.lo
        size[2] = obj.hi[2] - belief.support_z
        plan = plan_pick_place("shelf_search.remove", belief, obj, obj.center[:2], params,
                               RemovePlan, check_collisions=False, approach=approach,
                               size=size, from_xy=[float(obj.center[0]), float(obj.center[1])],
                               slot=slot, across=across_width(angled_hand_for(float(
                                   obj.center[1])), obj.lo, obj.hi, across_cap(obj)))
        plan.conflicts = conflicts
        plan.pitched_conflict = conflicts.get(PITCHED_HAND.approach, "")
        return plan

    def execute(self, robot: ArmRobot, plan: RemovePlan) -> Execution:
        tray = tray_contents(robot)
        # The planned slot, else the farthest usable one: the hand comes in along +X at
        # the tray's height, so a place behind an occupied slot would sweep its object off.
        usable = usable_tray_slots(sorted(tray), TRAY)
        if not usable:
            raise PrimitiveFailure(FailureReason.BLOCKED, "the holding tray is full")
        slot = plan.slot if plan.slot in usable else usable[-1]
        dst = tray_grasp(slot, plan.size)
        lift = plan.params.lift
        # Carried across in front of the tray (at the slot's retreat), then in along +X:
        # across at the pulled-out depth, the held object would sweep the tray's slots.
        tray_poses = [("in front of the tray slot", dst.point(x=dst.outside_x, dz=lift), 0.0),
                      ("the tray slot", dst.point(dz=lift), 0.0)]
        poses, carried = pick_place_poses(plan)[:3] + tray_poses, carried_to(plan.source, dst)
        approach = plan.approach
        if approach not in ANGLED:
            src = plan.source
            try:
                approach = pick_place_approach(robot, plan, poses, src.point(x=src.outside_x),
                                               pick_lines(plan) + place_lines(plan, carried, dst))
            except PrimitiveFailure as failure:
                # Neither straight hand reaches: the angled one of its side, if clear.
                side = angled_hand_for(src.y).approach
                if failure.reason != FailureReason.UNREACHABLE or plan.conflicts.get(side, "-"):
                    raise
                approach = side
        if approach in ANGLED:
            width = yield from angled_remove(
                robot, approach, plan.source, plan.across,
                tray_poses, lift, plan.params.speed, plan.params.approach_speed,
                plan.params.empty_width, f"object {plan.object}")
        else:
            width = yield from pick_and_place(robot, plan, poses, carried, dst, approach)
        record = {"object": plan.object, "tray_slot": slot,
                  "size": [float(v) for v in plan.size], "from": plan.from_xy,
                  "grasp_width": float(width)}  # sensed as the fingers closed on it
        tray[slot] = record
        if plan.params.return_home:
            yield from robot.go_home()
        return record
