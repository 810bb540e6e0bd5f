"""``shelf_search.replace``: take an object from the holding tray back onto a free shelf pose.

The counterpart of ``shelf_search.remove`` (its module docstring has the tray and the
records): the target is the record ``remove`` returned, or a planned move of
kind ``replace`` (the shelf planner's: its ``object`` is the tray slot, its
destination box the place on the shelf). The destination is the
record's ``destination`` ``[x, y]`` if given, else the free place nearest to
where the object came from whose footprint is known-free and whose path from
the front meets nothing. The same front pick-and-place motions, from the tray
to the shelf; every pose and line is checked before the arm moves.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from bt_clutter.beliefs.shelf import Move
from bt_clutter.contracts import ArmRobot
from bt_clutter.primitive import Execution, FailureReason, PrimitiveFailure
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.primitives._pick_place import (
    PickPlaceParams,
    PickPlacePlan,
    carried_to,
    pick_and_place,
)
from bt_clutter.primitives._shelf import (
    clear_hand,
    front_grasp,
    path_conflicts,
    require_shelf_belief,
)
from bt_clutter.primitives.remove import free_place, tray_contents, tray_grasp
from bt_clutter.registry import register_primitive


def record_of_move(target: Any) -> Any:
    """A planned ``replace`` move (a :class:`Move` or its dict) as the tray record replace
    takes: the slot (the move's ``object``), the size and the destination of its box;
    anything else unchanged."""
    if isinstance(target, dict) and target.get("kind") == "replace" and "destination" in target:
        target = Move.from_dict(target)
    if not isinstance(target, Move) or target.kind != "replace":
        return target
    lo, hi = np.asarray(target.dest_lo, dtype=float), np.asarray(target.dest_hi, dtype=float)
    return {"tray_slot": int(target.object), "size": [float(v) for v in hi - lo],
            "destination": [float(lo[0] + hi[0]) / 2.0, float(lo[1] + hi[1]) / 2.0],
            "approach": target.approach}


@dataclass(kw_only=True)
class ReplacePlan(PickPlacePlan):
    """A pick from a tray slot and a place on the shelf."""

    slot: int


@register_primitive("shelf_search.replace", params=PickPlaceParams, aliases=("panda.replace",))
class Replace(ArmPrimitive):
    """Take an object from the holding tray back onto a free shelf pose."""

    targets = ("move", "tray_record")

    def plan(self, belief: Any, target: Any, params: PickPlaceParams) -> ReplacePlan:
        belief = require_shelf_belief(belief)
        target = record_of_move(target)
        if not isinstance(target, dict) or "tray_slot" not in target or "size" not in target:
            raise PrimitiveFailure(FailureReason.NO_TARGET,
                                   "replace needs what remove returned ({tray_slot, size, ...})")
        size = np.asarray(target["size"], dtype=float)
        if "destination" in target:
            dest = np.asarray(target["destination"], dtype=float)
        else:
            near = np.asarray(target.get("from", (belief.box_lo + belief.box_hi)[:2] / 2.0))
            dest = free_place(belief, size, near)
        lo = np.array([dest[0] - size[0] / 2.0, dest[1] - size[1] / 2.0, belief.support_z])
        hi = np.array([dest[0] + size[0] / 2.0, dest[1] + size[1] / 2.0, belief.support_z + size[2]])
        slot = int(target["tray_slot"])
        approach = str(target.get("approach", ""))
        conflicts: dict[str, str] = {}
        if params.check_collisions:  # the planner's own path check (move_path)
            tlo, thi = lo.copy(), hi.copy()
            conflicts = path_conflicts("replace", belief, None, tlo, thi, lo, hi, tray_slot=slot)
            approach = clear_hand(conflicts, approach)
        return ReplacePlan("shelf_search.replace", target, object=target.get("object"),
                           slot=slot, source=tray_grasp(slot, size),
                           destination=front_grasp(lo, hi, belief.support_z),
                           dest_xy=[float(dest[0]), float(dest[1])],
                           pitched_conflict=conflicts.get("front_pitched", ""), params=params,
                           approach=approach, conflicts=conflicts)

    def execute(self, robot: ArmRobot, plan: ReplacePlan) -> Execution:
        tray = tray_contents(robot)
        if plan.slot not in tray:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"tray slot {plan.slot} is empty")
        src, dst, lift = plan.source, plan.destination, plan.params.lift
        # Off the tray, the object is carried to in front of the shelf, then placed.
        yield from pick_and_place(robot, plan, [
            ("the tray pre-grasp", src.point(x=src.outside_x), 0.0),
            ("the tray grasp", src.point(), 0.0),
            ("the pose in front of the shelf", dst.point(x=dst.outside_x, dz=lift), 0.0),
            ("the place", dst.point(dz=lift), 0.0)], carried_to(src, dst), dst)
        del tray[plan.slot]
        if plan.params.return_home:
            yield from robot.go_home()
        return {"object": plan.object, "kind": "replace", "destination": plan.dest_xy}
