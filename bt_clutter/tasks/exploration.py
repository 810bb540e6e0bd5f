"""Node types of exploration in clutter (thesis chapter 3, Algorithm 1) on grid beliefs.

* ``plan_exploration`` — one planning step at the blackboard ``horizon``:
  writes ``plan`` (a list of moves ``[[r, c], [r, c]]``), ``plan_gain`` and
  ``plan_ready`` (whether the plan is worth executing: it has gain, or it is
  the random baseline's). It FAILS with ``no valid moves`` when no move is
  possible, with ``no informative moves`` when moves remain but no plan at any
  horizon reveals anything, or — fixed-horizon baseline — with ``no
  information gain`` when its horizon finds none. Params ``plan_length``,
  ``observe``, ``no_repeat`` and ``random_rule`` choose how Algorithm 1 is read
  (:class:`~bt_clutter.planners.exploration.Reading`). An adaptive plan with zero
  gain SUCCEEDS with ``plan_ready: false`` so the tree's selector can raise
  the horizon (``trees/explore.yaml``) — the adaptive loop is a tree branch.
  Each ready plan adds to the run's metrics: ``plans`` (count), ``plans_h<H>``
  (per horizon) and ``planning_ms`` (all planning steps).
* ``explored`` — SUCCESS when every cell is known (``stop_when: explored``)
  or the target has been seen (``stop_when: target``, object search).

The search itself is :mod:`bt_clutter.planners.exploration`; the chapter-3
experiments run this tree (``bt-clutter experiment exploration``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from py_trees.common import Status

from bt_clutter.nodes.base import Node
from bt_clutter.params import build_params, param
from bt_clutter.planners.exploration import (
    GAIN_MODELS,
    OBSERVE,
    PLAN_LENGTHS,
    PLANNERS,
    RANDOM_RULES,
    Reading,
    plan,
    valid_moves,
)
from bt_clutter.registry import register_node


def stop_label(planner: str, moves_left: bool) -> str:
    """Why exploration stops short: no move at all, moves that can never reveal
    anything (the adaptive planner searched every horizon), or -- fixed horizon --
    none with gain at its horizon."""
    if not moves_left:
        return "no valid moves"
    return "no information gain" if planner == "fixed" else "no informative moves"


@dataclass(frozen=True)
class PlanExplorationParams:
    """Parameters of ``plan_exploration``."""

    planner: str = param("adaptive", doc="adaptive (Algorithm 1), fixed or random",
                         choices=PLANNERS)
    gain_model: str = param("optimistic", doc="line of sight through unknown cells when "
                            "simulating a plan", choices=GAIN_MODELS)
    max_horizon: int = param(0, doc="longest horizon worth trying (0: rows x cols)", minimum=0)
    plan_length: str = param("shortest", doc="shortest: the shortest plan of maximal gain; "
                             "exact: exactly `horizon` moves (Algorithm 1 as written)",
                             choices=PLAN_LENGTHS)
    observe: str = param("after_each", doc="when the robot looks: after_each move, or "
                         "after_plan (gain counted at the plan's end, as the PR2 did)",
                         choices=OBSERVE)
    no_repeat: bool = param(False, doc="no two consecutive moves of one object in a plan (the "
                            "PR2 rule, thesis 3.4.1)")
    random_rule: str = param("lively", doc="random baseline: lively (skip moves that leave no "
                             "move) or uniform (the thesis)", choices=RANDOM_RULES)


@register_node(
    "plan_exploration",
    params=PlanExplorationParams,
    reads=("belief", "horizon"),
    writes=("plan", "plan_gain", "plan_horizon", "plan_ready"),
    doc="Plan the move sequence of length `horizon` that reveals the most unknown cells.",
)
class PlanExploration(Node):
    def update(self) -> Status:
        belief = self.read("belief", None)
        if belief is None or not callable(getattr(belief, "knowledge", None)):
            return self.fail("no grid belief (observe with pipeline: grid first)")
        horizon = int(self.read("horizon", 1))
        k = belief.knowledge()
        o = build_params(PlanExplorationParams, self.params)
        planner = o.planner
        max_h = o.max_horizon or None
        reading = Reading(o.plan_length, o.observe, o.no_repeat, o.random_rule)
        result = plan(planner, k, horizon, self.ctx.node_rng(self), o.gain_model, max_h, reading)
        moves = [[list(src), list(dst)] for src, dst in result.moves]
        ready = bool(moves) and (result.gain > 0 or planner == "random")
        self.write("plan", moves)
        self.write("plan_gain", result.gain)
        self.write("plan_horizon", horizon)
        self.write("plan_ready", ready)
        self._log(moves, result.gain, horizon)
        metrics = self.ctx.run.metrics
        metrics["planning_ms"] = metrics.get("planning_ms", 0.0) + 1000.0 * result.seconds
        if ready:
            metrics["plans"] = metrics.get("plans", 0) + 1
            metrics[f"plans_h{horizon}"] = metrics.get(f"plans_h{horizon}", 0) + 1
        if result.exhausted or (planner == "fixed" and result.gain == 0):
            return self.fail(stop_label(planner, bool(valid_moves(k))))
        return Status.SUCCESS

    def _log(self, moves: list[list[list[int]]], gain: int, horizon: int) -> None:
        recorder = self.ctx.recorder
        if not recorder.enabled:
            return
        text = " ; ".join(f"{s} -> {d}" for s, d in moves) or "(no move)"
        recorder.text("world/plan/text", f"H={horizon} gain={gain}: {text}")
        recorder.scalar("metrics/plan_gain", gain)
        recorder.scalar("metrics/horizon", horizon)
        if moves:
            import numpy as np

            strips = [np.array([[s[1], s[0], 1.2], [d[1], d[0], 1.2]], dtype=float)
                      for s, d in moves]
            recorder.strips("world/plan/moves", strips, colors=[(250, 170, 30)] * len(strips),
                            radii=0.06)
        else:
            recorder.clear("world/plan/moves")


@dataclass(frozen=True)
class ExploredParams:
    """Parameters of ``explored``."""

    stop_when: str = param("explored", doc="explored: every cell known; target: target seen",
                           choices=("explored", "target"))
    target: str = param("target", doc="label of the searched object (stop_when: target)")


@register_node(
    "explored",
    params=ExploredParams,
    reads=("belief",),
    doc="SUCCESS when the grid belief has no unknown cell (or the target has been seen).",
)
class Explored(Node):
    def update(self) -> Status:
        belief: Any = self.read("belief", None)
        if belief is None:
            return self.fail("nothing observed yet")
        o = build_params(ExploredParams, self.params)
        if o.stop_when == "target":
            label = o.target
            if belief.find(label) is not None:
                return Status.SUCCESS
            return self.fail(f"{label!r} not seen yet")
        if belief.explored:
            return Status.SUCCESS
        return self.fail(f"{belief.unknown_count} unknown cells")
