"""Node types of fetching the shelf search's target once it is seen (``trees/fetch.yaml``).

* ``plan_target_clearance`` — one planning step of
  :func:`bt_clutter.planners.shelf.clearance.plan_clearance` on the ``belief``: the
  search planner's moves (picks, pushes, removes to the tray, with the same settings
  as ``plan_shelf_search``) scored by "the target's grasp path is clear", two moves
  ahead when no single move clears it (a third object moved to make room). Writes
  ``plan`` (one move, ``Move.as_dict``, or none), ``plan_gain`` (the fraction of
  the objects in the path the move takes out) and ``target_clear`` (true when
  nothing stands in the path: nothing to plan). FAILS with ``target not seen``,
  ``target out of reach`` or ``no valid moves``. Run metrics ``clearance_plans`` and
  ``moves_when_clear`` (the moves executed when it first found the path clear). A
  clearing move the robot refused or failed (``failed_targets``) is not planned again;
  while the robot's record says the tray holds anything, no place whose hand
  comes within ``tray_margin`` of the tray's footprint is planned.
* ``target_fetched`` — after the remove of the target and an observation: SUCCESS
  when the robot's own senses say it holds / placed it: the remove's outcome has
  the gripper closed on an object of the target's width (``grasp_width`` between
  the target's narrower side and its footprint's diagonal, the target turned any way
  about the vertical, give or take ``width_tolerance``; and the remove's carry checks
  the fingers never opened on nothing on the way), and the shelf camera no longer
  sees the target on the shelf. Writes run metric ``target_fetched`` (0 from the
  start of the run, 1 once the check passes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from py_trees.common import Status

from bt_clutter.beliefs.shelf import Move, ShelfBelief
from bt_clutter.contracts import HasFrontReach, HasTray
from bt_clutter.domain.shelf import TARGET
from bt_clutter.nodes.base import Node
from bt_clutter.params import build_params, group, param
from bt_clutter.planners.shelf import SearchParams
from bt_clutter.planners.shelf.clearance import NOWHERE, plan_clearance
from bt_clutter.primitives.remove import tray_contents
from bt_clutter.registry import register_node
from bt_clutter.tasks.shelf import REFUSALS, moves_so_far

# The sensed width may differ this much from the target's (fingers squeeze, sensing noise).
WIDTH_TOLERANCE = 0.01
MOVE_FIELDS = {"object", "kind", "source", "destination"}  # Move.as_dict's keys
# The hand keeps this far (m) off the tray's footprint while it holds anything. Placing by
# the shelf's -Y front corner (y -0.28 and -0.29, the housing reaching 4 cm into the tray's
# band) knocked what stood there off it; by 4 cm more objects had nowhere to go.
TRAY_MARGIN = 0.01


@dataclass(frozen=True)
class PlanTargetClearanceParams:
    tray: bool = param(True, doc="also plan removes to the world's holding tray, while it "
                       "has free slots (the slot the target needs is kept: one slot less)")
    tray_margin: float = param(
        TRAY_MARGIN, doc="while the tray holds anything, no place whose hand comes "
        "this close to the tray's footprint (in front of the shelf's -Y side)",
        minimum=0.0, unit="m")
    search: SearchParams = group(SearchParams)


@register_node(
    "plan_target_clearance",
    params=PlanTargetClearanceParams,
    reads=("belief", "failed_targets?"),
    writes=("plan", "plan_gain", "target_clear"),
    doc="Plan the move that clears the seen target's grasp path most (the search planner's "
        "moves; two moves ahead, a third object first, when no single move clears it).",
)
class PlanTargetClearance(Node):
    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        self.settings = build_params(PlanTargetClearanceParams, params)
        self._refused: list[Move] = []  # the clearing moves the robot refused or failed

    def _remember_refusals(self) -> None:
        """The clearing moves the robot refused or failed (``plan_shelf_search``'s
        :data:`~bt_clutter.tasks.shelf.REFUSALS`, from ``failed_targets``): not planned
        again while an object stands where their source stood."""
        for record in self.read("failed_targets", None) or ():
            if not isinstance(record, dict) or record.get("reason") not in REFUSALS:
                continue
            move = record.get("target")
            if isinstance(move, dict) and move.keys() >= MOVE_FIELDS:
                move = Move.from_dict(move)
            if isinstance(move, Move) and move not in self._refused:
                self._refused.append(move)

    def update(self) -> Status:
        belief = self.read("belief", None)
        if not isinstance(belief, ShelfBelief):
            return self.fail("no shelf belief (observe with pipeline: shelf first)")
        reach_world = self.ctx.world_if(HasFrontReach)
        self._remember_refusals()
        params = self.settings.search.updated(
            reach=reach_world.front_reach() if reach_world is not None else None,
            refused=tuple(self._refused), **self._tray())
        plan = plan_clearance(belief, params, self.ctx.node_rng(self), avoid=self._avoid())
        self.write("plan", [m.as_dict() for m in plan.moves])
        self.write("plan_gain", plan.gain)
        self.write("target_clear", not plan.exhausted and not plan.moves)
        if plan.exhausted:
            return self.fail(plan.reason)
        metrics = self.ctx.run.metrics
        if plan.moves:
            metrics["clearance_plans"] = metrics.get("clearance_plans", 0) + 1
        else:  # the path is clear: the moves made so far are the search's and the clearing's
            metrics.setdefault("moves_when_clear", moves_so_far(self.ctx.run))
        return Status.SUCCESS

    def _avoid(self) -> np.ndarray:
        """The tray's footprint, grown by ``tray_margin``, while the robot's record says it
        holds anything (the hand placing an object by the shelf's -Y front corner would sweep
        what stands there); nothing otherwise."""
        world = self.ctx.world_if(HasTray)
        if world is None or world.robot is None or not tray_contents(world.robot):
            return NOWHERE
        tray, m = world.tray, self.settings.tray_margin
        return np.array([[tray.center_x - tray.half_x - m, tray.center_y - tray.half_y - m,
                          tray.center_x + tray.half_x + m, tray.center_y + tray.half_y + m]])

    def _tray(self) -> dict[str, Any]:
        """Free tray slots by the robot's record, less the one the target needs."""
        world = self.ctx.world_if(HasTray)
        if not self.settings.tray or world is None or world.robot is None:
            return {}
        tray = world.tray
        free = tray.slots - len(tray_contents(world.robot)) - 1
        return {"tray_layout": tray, "tray_slots": max(0, free)}


def target_widths(tolerance: float) -> tuple[float, float]:
    """The widths the fingers can close at on the upright target, turned any way about the
    vertical: from its narrower side to its footprint's diagonal, give or take ``tolerance``."""
    x, y = TARGET.size[0], TARGET.size[1]
    return min(x, y) - tolerance, float(np.hypot(x, y)) + tolerance


@dataclass(frozen=True)
class TargetFetchedParams:
    width_tolerance: float = param(WIDTH_TOLERANCE, doc="how far the sensed grasp width may "
                                   "be from the target's known width", minimum=0.0, unit="m")


@register_node(
    "target_fetched",
    params=TargetFetchedParams,
    reads=("belief", "last_outcome"),
    doc="SUCCESS when the gripper closed on an object of the target's width and the camera "
        "no longer sees the target on the shelf.",
)
class TargetFetched(Node):
    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        # 0 until the check passes, also in a run that never gets here (the search or the
        # clearing failed first).
        ctx.run.metrics.setdefault("target_fetched", 0)

    def update(self) -> Status:
        tolerance = build_params(TargetFetchedParams, self.params).width_tolerance
        self.ctx.run.metrics["target_fetched"] = 0
        outcome = self.read("last_outcome", None)
        belief = self.read("belief", None)
        if not isinstance(outcome, dict) or "grasp_width" not in outcome:
            return self.fail("no grasp to check (remove the target first)")
        width = float(outcome["grasp_width"])
        low, high = target_widths(tolerance)
        if not low <= width <= high:
            return self.fail(f"the gripper closed at {width * 100:.1f} cm: the target is "
                             f"{low * 100:.1f}-{high * 100:.1f} cm across the fingers")
        if not isinstance(belief, ShelfBelief):
            return self.fail("nothing observed after the remove")
        if belief.target is not None and not belief.target_remembered:
            return self.fail("the camera still sees the target on the shelf")
        self.ctx.run.metrics["target_fetched"] = 1
        return Status.SUCCESS
