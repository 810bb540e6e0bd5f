"""``panda.replace``: take an object from the holding tray back onto a free shelf pose.

The counterpart of ``panda.remove`` (its module docstring has the tray and the
records): the target is the record ``remove`` returned, or a planned move of
kind ``replace`` (the shelf planner's: its ``object`` is the tray slot, its
destination box the place on the shelf). The destination is the
record's ``destination`` ``[x, y]`` if given, else the free place nearest to
where the object came from whose footprint is known-free and whose path from
the front meets nothing. The same front pick-and-place motions, from the tray
to the shelf; every pose and line is checked before the arm moves.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from bt_clutter.beliefs.shelf import Move
from bt_clutter.contracts import ArmRobot
from bt_clutter.params import Param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import ArmPrimitive, options
from bt_clutter.primitives._shelf import (
    FrontGrasp,
    as_shelf_failure,
    front_grasp,
    require_shelf_belief,
    retreat_from_shelf,
)
from bt_clutter.primitives.relocate import (
    PARAMS,
    pick_lines,
    pick_motion,
    pick_place_approach,
    place_lines,
    place_motion,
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
            "destination": [float(lo[0] + hi[0]) / 2.0, float(lo[1] + hi[1]) / 2.0]}


@register_primitive("panda.replace")
class Replace(ArmPrimitive):
    """Take an object from the holding tray back onto a free shelf pose."""

    params: ClassVar[dict[str, Param]] = PARAMS

    def plan(self, belief: Any, target: Any, **params: Any) -> Plan:
        opts = options(self.params, params)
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
        return Plan("panda.replace", target, {
            "object": target.get("object"), "slot": slot,
            "source": tray_grasp(slot, size), "destination": front_grasp(lo, hi, belief.support_z),
            "dest_xy": [float(dest[0]), float(dest[1])], **opts})

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        d = plan.data
        tray = tray_contents(robot)
        if d["slot"] not in tray:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"tray slot {d['slot']} is empty")
        src: FrontGrasp = d["source"]
        dst: FrontGrasp = d["destination"]
        lift = float(d["lift"])
        # Off the tray, the object is carried to in front of the shelf, then placed.
        lifted = FrontGrasp(src.x, src.y, src.z, src.width, src.outside_x, dst.outside_x)
        d = {**d, "approach": pick_place_approach(robot, d, [
            ("the tray pre-grasp", src.point(x=src.outside_x), 0.0),
            ("the tray grasp", src.point(), 0.0),
            ("the pose in front of the shelf", dst.point(x=dst.outside_x, dz=lift), 0.0),
            ("the place", dst.point(dz=lift), 0.0)], src.point(x=src.outside_x),
            pick_lines(d) + place_lines(d, lifted, dst))}
        try:
            yield from pick_motion(robot, d)
            yield from place_motion(robot, d, lifted, dst)
        except PrimitiveFailure as failure:
            yield from retreat_from_shelf(robot, approach=d["approach"])
            raise as_shelf_failure(failure) from None
        del tray[d["slot"]]
        if d["return_home"]:
            yield from robot.go_home()
        return {"object": d["object"], "kind": "replace", "destination": d["dest_xy"]}
