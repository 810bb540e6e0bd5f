"""Node types of interactive object search on a shelf (thesis 3.4, Fig. 3.9).

* ``plan_shelf_search`` — one planning step at the blackboard ``horizon``
  (:func:`bt_clutter.planners.shelf.plan_step` on the ``belief``): writes
  ``plan`` (a list of moves, ``Move.as_dict``), ``plan_gain`` (the fraction of
  target-pose samples the plan reveals), ``plan_horizon`` and ``plan_ready``.
  Like ``plan_exploration`` it SUCCEEDS with ``plan_ready: false`` when an
  adaptive plan has no gain, so the tree raises the horizon (the shared
  ``trees/subtrees/horizon.yaml``); it FAILS with ``target not here``
  (no hidden space can hold the target), ``no valid moves`` or, for the greedy
  baseline, ``no information gain``. Run metrics: ``plans``, ``plans_h<H>``,
  ``planning_ms``, ``planning_ms_h<H>`` and ``planning_steps_h<H>`` (every
  planning step at horizon H), ``target_samples`` (of the last step). With a
  recording it logs Fig. 3.10's planning panels: the target-pose samples, the
  movable objects and the chosen moves as source and destination boxes.
  Beyond the thesis (each with a parameter that turns it off): removes to the
  world's holding tray while the robot's own tray record shows a free slot, and
  with the tray full a replace (a tray object back onto a free shelf pose) that
  frees a slot for the next move's remove (``tray``), boxes up to ``max_grasp_width`` planned as picks, and the moves
  the robot refused or failed this search (unreachable, collision or blocked in
  ``failed_targets``, also when a fallback push then succeeded) never proposed again
  (``remember_refusals``; also a move that slipped while its object stayed where
  it stood: the same push slides it the same way), and before the search gives
  up, one more plan with the thesis' destination rules (``thesis_last_resort``);
  and no target pose in space seen free, also where a box was put since (the
  target does not move; the thesis' free state, which counts such a box's
  footprint as hidden, only before giving up: ``seen_free_stays_free``).
  The world's reach model (``HasFrontReach``) and its tray (``HasTray``) are used
  when the world has them (``ctx.world_if``): without, every pose counts as
  reachable and no remove is planned.
* ``target_found`` — SUCCESS when perception sees the target (its size and colour).
* ``move_is`` — SUCCESS when the blackboard ``move`` is of ``kind`` (pick, push, remove
  or replace).
* ``move_landed`` — after a move and an observation: SUCCESS when an object
  stands within ``tolerance`` of where the move put it (a remove: the object is
  on the tray, by the robot's record), else FAILURE ``slipped`` (written to
  ``last_failure``, counted as metric ``slips``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from py_trees.common import Status

from bt_clutter.beliefs.shelf import Move, ShelfBelief
from bt_clutter.contracts import HasFrontReach, HasTray
from bt_clutter.nodes.base import Node
from bt_clutter.params import Param, build_params, group, param
from bt_clutter.planners.shelf import (
    PLANNERS,
    REMOVE,
    REPLACE,
    SearchParams,
    SearchProblem,
    ShelfPlan,
    TrayItem,
    plan_step,
)
from bt_clutter.primitives.remove import tray_contents
from bt_clutter.registry import register_node

# Colours of the recording's planning panels (RGB 0-255).
SAMPLE_COLOR = (40, 200, 60)
MOVABLE_COLOR = (240, 200, 40)
SOURCE_COLOR = (170, 60, 200)
DEST_COLOR = (40, 200, 90)
MAX_LOGGED_SAMPLES = 2000
TRAY_RECORD_COLOR = (250, 200, 80)
# Failure reasons after which a move is not proposed again: the robot's IK or its
# collision check would refuse it the same way, and a move that slipped (its object not
# where the move put it) and left its object where it stood would slip the same way (the
# refusal holds only for the object still standing at the move's source).
REFUSALS = ("unreachable", "collision", "blocked", "slipped")
_MOVE_FIELDS = {"object", "kind", "source", "destination"}  # Move.as_dict's keys


@dataclass(frozen=True)
class PlanShelfSearchParams:
    """Parameters of ``plan_shelf_search``: the node's own, and the planner's settings a
    tree may set (declared once, in :mod:`bt_clutter.planners.shelf.settings`)."""

    planner: str = param("adaptive", doc="adaptive (Algorithm 1), greedy (horizon 1) or random",
                         choices=PLANNERS)
    max_horizon: int = param(2, doc="longest horizon tried before 'no valid moves'", minimum=1)
    remember_refusals: bool = param(True, doc="never propose again a move the robot refused or "
                                    "failed (unreachable, collision, blocked, or slipped with "
                                    "its object still at the source) this search")
    tray: bool = param(True, doc="also plan removes to the world's holding tray, while it has "
                       "free slots (beyond the thesis' pick / push; false: the thesis' moves)")
    keep_tray_slots: int = param(0, doc="tray slots never planned for a remove (kept free for "
                                 "what comes after the search: fetch.yaml keeps one for the "
                                 "target)", minimum=0)
    search: SearchParams = group(SearchParams)


@register_node(
    "plan_shelf_search",
    params=PlanShelfSearchParams,
    reads=("belief", "horizon", "move?", "last_failure?", "failed_targets?"),
    writes=("plan", "plan_gain", "plan_horizon", "plan_ready"),
    doc="Plan the moves (pick or push) that reveal the most target-pose samples at `horizon`.",
)
class PlanShelfSearch(Node):
    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        self.settings = build_params(PlanShelfSearchParams, params)
        self._refused: list[Move] = []  # the robot's own record of the moves it failed

    def _remember_refusals(self) -> None:
        """The moves the robot refused or failed (:data:`REFUSALS`): not proposed again
        this search while an object stands where their source stood (the planner's
        refusal matching). Read from ``failed_targets``, every primitive failure on a
        move, which a later success (a pick's fallback push) does not clear, and from
        ``last_failure`` after the blackboard ``move`` (``move_landed``'s ``slipped``)."""
        failures = [(r.get("reason"), r.get("target"))
                    for r in self.read("failed_targets", None) or () if isinstance(r, dict)]
        failures.append((self.read("last_failure", None), self.read("move", None)))
        for reason, move in failures:
            if reason not in REFUSALS:
                continue
            if isinstance(move, dict) and move.keys() >= _MOVE_FIELDS:
                move = Move.from_dict(move)
            if isinstance(move, Move) and move not in self._refused:
                self._refused.append(move)

    def update(self) -> Status:
        belief = self.read("belief", None)
        if not isinstance(belief, ShelfBelief):
            return self.fail("no shelf belief (observe with pipeline: shelf first)")
        horizon = int(self.read("horizon", 1))
        own = self.settings
        planner = own.planner
        if own.remember_refusals:
            self._remember_refusals()
        # The robot's reach model (its IK among the shelf's boards), when the world has one.
        reach_world = self.ctx.world_if(HasFrontReach)
        params = own.search.updated(
            reach=reach_world.front_reach() if reach_world is not None else None,
            refused=tuple(self._refused), **self._tray())
        result, problem = plan_step(planner, belief, horizon, params, self.ctx.node_rng(self),
                                    own.max_horizon)
        moves = [m.as_dict() for m in result.moves]
        ready = bool(moves) and (result.gain > 0 or planner == "random")
        self.write("plan", moves)
        self.write("plan_gain", result.gain)
        self.write("plan_horizon", result.horizon)
        self.write("plan_ready", ready)
        metrics = self.ctx.run.metrics
        ms = 1000.0 * result.seconds
        h = result.horizon
        metrics["planning_ms"] = metrics.get("planning_ms", 0.0) + ms
        metrics[f"planning_ms_h{h}"] = metrics.get(f"planning_ms_h{h}", 0.0) + ms
        metrics[f"planning_steps_h{h}"] = metrics.get(f"planning_steps_h{h}", 0) + 1
        metrics["target_samples"] = result.samples
        if ready:
            metrics["plans"] = metrics.get("plans", 0) + 1
            metrics[f"plans_h{h}"] = metrics.get(f"plans_h{h}", 0) + 1
        self._log(result, problem)
        if result.exhausted:
            return self.fail(result.reason)
        return Status.SUCCESS

    def _tray(self) -> dict[str, Any]:
        """The tray's free slots and what stands on it, from the robot's own record of what
        it put there."""
        world = self.ctx.world_if(HasTray)
        if not self.settings.tray or world is None or world.robot is None:
            return {}
        tray = world.tray
        contents = tray_contents(world.robot)
        items = tuple(TrayItem(int(slot), (float(r["size"][0]), float(r["size"][1]),
                                           float(r["size"][2])))
                      for slot, r in sorted(contents.items()))
        free = tray.slots - len(contents) - self.settings.keep_tray_slots
        return {"tray_layout": tray, "tray_slots": max(0, free),
                "tray_items": items}

    def _log(self, result: ShelfPlan, problem: SearchProblem) -> None:
        recorder = self.ctx.recorder
        if not recorder.enabled:
            return
        text = " ; ".join(f"{m.kind} object {m.object} by ({m.displacement[0]:+.3f}, "
                          f"{m.displacement[1]:+.3f})" for m in result.moves) or "(no move)"
        recorder.text("world/plan/text", f"H={result.horizon} gain={result.gain:.3f} "
                      f"({result.revealed}/{result.samples} samples, {result.seconds * 1000:.0f} ms): "
                      f"{text}" + (f" -- {result.reason}" if result.reason else ""))
        recorder.scalar("metrics/plan_gain", result.gain)
        recorder.scalar("metrics/horizon", result.horizon)
        if problem.k:
            keep = np.linspace(0, problem.k - 1, min(problem.k, MAX_LOGGED_SAMPLES)).astype(int)
            xy = problem.poses[keep, :2]
            z = np.full(len(keep), problem.belief.support_z
                        + problem.params.sampling.target_size[2] / 2.0)
            recorder.points("world/plan/target_samples", np.column_stack([xy, z]),
                            colors=np.array([SAMPLE_COLOR] * len(keep), dtype=np.uint8),
                            radii=0.002)
        else:
            recorder.clear("world/plan/target_samples")
        movable = [o for o, m in zip(problem.objects, problem.movable_now(), strict=True) if m]
        if movable:
            recorder.boxes("world/plan/movable", [o.center for o in movable],
                           [o.half for o in movable], labels=[f"movable {o.id}" for o in movable],
                           colors=np.array([MOVABLE_COLOR] * len(movable), dtype=np.uint8))
        else:
            recorder.clear("world/plan/movable")
        if result.moves:
            for name, lo, hi, color in (("source", "source_lo", "source_hi", SOURCE_COLOR),
                                        ("destination", "dest_lo", "dest_hi", DEST_COLOR)):
                los = np.array([getattr(m, lo) for m in result.moves])
                his = np.array([getattr(m, hi) for m in result.moves])
                recorder.boxes(f"world/plan/move_{name}", (los + his) / 2.0, (his - los) / 2.0,
                               labels=[f"{i + 1}: {m.kind} {m.object}"
                                       for i, m in enumerate(result.moves)],
                               colors=np.array([color] * len(result.moves), dtype=np.uint8))
            # The plan as arrows from each source to its destination, labelled with the
            # plan's gain (the fraction of target samples it reveals).
            starts = np.array([(np.asarray(m.source_lo) + np.asarray(m.source_hi)) / 2.0
                               for m in result.moves])
            ends = np.array([(np.asarray(m.dest_lo) + np.asarray(m.dest_hi)) / 2.0
                             for m in result.moves])
            recorder.arrows("world/plan/move", starts, ends - starts,
                            labels=[f"{i + 1}: {m.kind} {m.object}, plan gain {result.gain:.3f}"
                                    for i, m in enumerate(result.moves)],
                            colors=np.array([DEST_COLOR] * len(result.moves), dtype=np.uint8),
                            radii=0.004)
        else:
            recorder.clear("world/plan/move_source")
            recorder.clear("world/plan/move_destination")
            recorder.clear("world/plan/move")
        self._log_tray(recorder)

    def _log_tray(self, recorder: Any) -> None:
        """What the robot's own record says stands on the tray, as boxes on its slots."""
        tray = self._tray()
        items = tray.get("tray_items", ())
        layout = tray.get("tray")
        if not items or layout is None:
            recorder.clear("world/tray/records")
            return
        centers, halves = [], []
        for item in items:
            x, y = layout.slot_xy(item.slot)
            centers.append([x, y, layout.top_z + item.size[2] / 2.0])
            halves.append([v / 2.0 for v in item.size])
        recorder.boxes("world/tray/records", centers, halves,
                       labels=[f"tray slot {i.slot}: the robot's record" for i in items],
                       colors=np.array([TRAY_RECORD_COLOR] * len(items), dtype=np.uint8))


MOVE_SLOTS = ("relocate", "push", "remove", "replace")


def moves_so_far(run: Any) -> int:
    """Executed runs of the move slots in this run (the robot moved, planned or not)."""
    return sum(int(run.primitive_stats.get(slot, {}).get("executions", 0)) for slot in MOVE_SLOTS)


@register_node("target_found", reads=("belief",),
               doc="SUCCESS when perception sees the target (by its known size and colour); "
                   "the first time, run metrics target_seen = 1 and moves_when_seen.")
class TargetFound(Node):
    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        ctx.run.metrics.setdefault("target_seen", 0)

    def update(self) -> Status:
        belief: Any = self.read("belief", None)
        if not isinstance(belief, ShelfBelief):
            return self.fail("nothing observed yet")
        if belief.target is not None:
            m = self.ctx.run.metrics
            if not m.get("target_seen"):
                m["target_seen"] = 1
                m["moves_when_seen"] = moves_so_far(self.ctx.run)
            return Status.SUCCESS
        return self.fail("target not seen yet")


@register_node("move_is",
               params={"kind": Param(str, doc="pick, push, remove or replace",
                                     choices=("pick", "push", REMOVE, REPLACE))},
               reads=("move",),
               doc="SUCCESS when the blackboard `move` is a pick, a push, a remove or a replace.")
class MoveIs(Node):
    def update(self) -> Status:
        move = self.read("move", None)
        kind = move.get("kind") if isinstance(move, dict) else getattr(move, "kind", None)
        if kind == self.params["kind"]:
            return Status.SUCCESS
        return self.fail(f"the move is a {kind}")


@dataclass(frozen=True)
class MoveLandedParams:
    tolerance: float = param(0.04, doc="how far the object may end from where the move put it",
                             minimum=0.0, unit="m")


@register_node(
    "move_landed",
    params=MoveLandedParams,
    reads=("move", "belief", "last_outcome?"),
    writes=("last_failure",),
    doc="After a move: FAILURE 'slipped' when no object stands where the move put it.",
)
class MoveLanded(Node):
    def update(self) -> Status:
        belief = self.read("belief", None)
        move = self.read("move", None)
        if not isinstance(belief, ShelfBelief) or move is None:
            return self.fail("no move or belief to check")
        if belief.target is not None:
            return Status.SUCCESS  # the search is over; where the object went does not matter
        outcome = self.read("last_outcome", None)
        kind = move.get("kind") if isinstance(move, dict) else getattr(move, "kind", None)
        if kind == REMOVE and isinstance(outcome, dict) and "tray_slot" in outcome:
            return Status.SUCCESS  # on the tray (the robot's record), out of the camera's view
        if isinstance(outcome, dict) and "destination" in outcome:
            where = np.asarray(outcome["destination"], dtype=float)[:2]
        else:
            m = Move.from_dict(move) if isinstance(move, dict) else move
            where = (np.asarray(m.dest_lo[:2]) + np.asarray(m.dest_hi[:2])) / 2.0
        tolerance = build_params(MoveLandedParams, self.params).tolerance
        dists = [float(np.linalg.norm(o.center[:2] - where)) for o in belief.objects]
        if dists and min(dists) <= tolerance:
            return Status.SUCCESS
        metrics = self.ctx.run.metrics
        metrics["slips"] = metrics.get("slips", 0) + 1
        self.write("last_failure", "slipped")
        nearest = f"{min(dists) * 100:.1f} cm" if dists else "no object seen"
        return self.fail(f"slipped: no object within {tolerance * 100:.0f} cm of "
                         f"({where[0]:.3f}, {where[1]:.3f}) (nearest {nearest})")
