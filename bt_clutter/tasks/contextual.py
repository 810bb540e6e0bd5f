"""Node types of contextual object search (thesis chapter 4, Algorithm 2).

They talk to the contextual belief interface only
(:func:`bt_clutter.beliefs.contextual.as_contextual`: cells free / occupied /
categorized / unknown, visible objects, the MRF belief with P_Y and H(Y)), so
``trees/contextual_search.yaml`` runs on any world whose perception produces
one — the contextual grid here, a shelf later — with only the world and the
primitive slots rebound.

* ``plan_search`` — one branch of Algorithm 2's decision at the blackboard
  ``horizon`` (:func:`bt_clutter.planners.contextual.plan_branch`): ``first``
  (the forced first categorization), ``threshold`` (reveal the cell whose P_Y
  exceeds the threshold), ``gain`` (the action of largest positive gain) or
  ``fallback`` (no horizon helped: reveal the likeliest cell). SUCCESS writes
  the action (``action_kind``, ``action_target`` for the primitive slot,
  ``action_gain``, ``plan_ready: true``); FAILURE says why the branch does
  not apply. Each decision adds to the run's metrics: ``decisions``,
  ``planning_ms``, ``max_decision_ms``, ``lbp_solves``, ``horizon_raises``,
  ``branch_<name>``, and the solver's fallbacks so far (``lbp_nonconverged``,
  ``lbp_retried``, ``lbp_gibbs``, ``lbp_gibbs_sweeps``: loopy BP did not
  converge, a damped retry or Gibbs solved it; ``docs/contextual-accuracy.md``).
* ``target_visible`` — SUCCESS once the target object has been seen.
* ``learn_categories`` — folds the categorizer's answer (``last_outcome`` of the
  categorize primitive) into the belief; counts ``categorized_objects``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from py_trees.common import Status

from bt_clutter.beliefs.contextual import ContextualBelief, as_contextual
from bt_clutter.beliefs.contextual_pictures import action_image
from bt_clutter.beliefs.search_state import TAKE, MoveKey, SearchState
from bt_clutter.nodes.base import Node
from bt_clutter.params import build_params, param
from bt_clutter.planners.contextual import (
    BRANCHES,
    DEFAULT_MAX_HORIZON,
    DEFAULT_THRESHOLD,
    PLANNERS,
    Decision,
    plan_branch,
)
from bt_clutter.primitive import primitive_params
from bt_clutter.primitives.categorize import CloudCategorizer, PerfectOracle, median_minutes
from bt_clutter.registry import register_node

NO_BELIEF = "no contextual belief (observe with pipeline: contextual first)"


def categorizer_seconds(primitive: Any, objects: int = 1) -> float:
    """Expected seconds until the categorize slot's model answers for ``objects`` objects
    posted at once, at its default parameters: the oracle's latency; for the cloud
    categorizer the expected slowest of ``objects x workers`` log-normal answer times
    (appendix 4.7.2). 0 for a slot without a known model."""
    factory = getattr(primitive, "categorizer", None)
    if not callable(factory):
        return 0.0
    model = factory(primitive_params(primitive))
    if isinstance(model, PerfectOracle):
        return float(model.latency_s)
    if isinstance(model, CloudCategorizer):
        from scipy import integrate, stats

        k = objects * model.workers
        dist = stats.lognorm(model.sigma, scale=60.0 * median_minutes(model.reward))
        value, _ = integrate.quad(lambda t: 1.0 - float(dist.cdf(t)) ** k, 0.0, np.inf)
        return float(value)
    return 0.0


MOVE_SLOTS = ("relocate", "remove", "replace")


def failed_move_key(state: SearchState, record: dict[str, Any]) -> MoveKey | None:
    """The move a ``failed_targets`` record names, in ``state`` (None: not a move, or its
    object is no longer where it was)."""
    kind, target = record.get("slot"), record.get("target")
    if kind not in MOVE_SLOTS or not isinstance(target, list | tuple) or not target:
        return None
    try:
        cells = [target] if not isinstance(target[0], list | tuple) else list(target)
        indices = tuple(state.index((int(c[0]), int(c[1]))) for c in cells)
    except (TypeError, ValueError, IndexError):
        return None
    if len(indices) != (2 if kind == "relocate" else 1):
        return None
    return state.move_key(str(kind), indices)


def failed_move_keys(state: SearchState, record: dict[str, Any]) -> list[MoveKey]:
    """The refusal memory's keys for a ``failed_targets`` record: the move itself, and
    (a primitive that said its failure is ``about`` the object: it cannot be taken from
    where it stands) every relocate and remove of that object from that cell, one key per
    cell the record says was in the way (``blocked_by``; -1: none named)."""
    key = failed_move_key(state, record)
    if key is None:
        return []
    if record.get("about") == "object" and key[0] in ("relocate", "remove"):
        blockers = [state.index((int(c[0]), int(c[1]))) for c in record.get("blocked_by") or ()
                    if isinstance(c, list | tuple) and len(c) == 2]
        return [key, *((TAKE, key[1], key[2], b) for b in blockers or (-1,))]
    return [key]


def _contextual(node: Node) -> ContextualBelief | None:
    belief = as_contextual(node.read("belief", None))
    if belief is not None:
        count_inference(node, belief)
    return belief


def count_inference(node: Node, belief: ContextualBelief) -> None:
    """The run's metrics get the solver's fallback counts (one solver per run, held by the
    belief perception keeps updating; its counts only grow)."""
    m = node.ctx.run.metrics
    for key, value in belief.solver.stats.as_metrics().items():
        m[key] = max(int(m.get(key, 0)), value)


@dataclass(frozen=True)
class PlanSearchParams:
    """Parameters of ``plan_search``."""

    planner: str = param("contextual-sc", doc="random, move-only, contextual-sc (one "
                         "categorization per search), contextual-sc-per-action, contextual-mc "
                         "or pomcp (pomdp-py's POMCP on the same prior, gain branch only)",
                         choices=PLANNERS)
    branch: str = param("gain", doc="first, threshold, gain or fallback (Algorithm 2)",
                        choices=BRANCHES)
    threshold: float = param(DEFAULT_THRESHOLD, doc="P_Y above which the likeliest cell is "
                             "revealed directly (threshold branch)")
    max_horizon: int = param(DEFAULT_MAX_HORIZON, doc="longest horizon the gain branch tries")
    target_outcome: bool = param(False, doc="score 'the revealed object is the target' as its "
                                 "own next state (not in the thesis)")
    max_categorized: int = param(0, doc="stop categorizing once this many objects are "
                                 "categorized (0: the planner's own limit; contextual-sc: 1)")
    time_cost: float = param(0.0, doc="nats of H(Y) one second of categorizer time costs, "
                             "subtracted from categorize gains (0: the thesis' comparison)",
                             minimum=0.0, unit="nats/s")
    categorize_seconds: float | None = param(None, doc="seconds one categorization takes "
                                             "(null: the expected answer time of the "
                                             "categorize slot's model)", minimum=0.0, unit="s")
    pomcp_simulations: int = param(50, doc="pomcp: POMCP simulations per decision (the "
                                   "decision-time budget; a count, so runs are deterministic)",
                                   minimum=1)
    pomcp_particles: int = param(64, doc="pomcp: Gibbs particles of the root belief", minimum=1)


@register_node(
    "plan_search",
    params=PlanSearchParams,
    reads=("belief", "horizon", "failed_targets?", "refused_moves?"),
    writes=("action_kind", "action_target", "action_gain", "plan_ready", "decision_ms",
            "refused_moves"),
    doc="One branch of Algorithm 2: write the action it chooses, or FAIL when it has none. "
        "A move the robot refused or failed is not proposed again for the same object "
        "in the same place.",
)
class PlanSearch(Node):
    def update(self) -> Status:
        belief = _contextual(self)
        if belief is None:
            return self.fail(NO_BELIEF)
        o = build_params(PlanSearchParams, self.params)
        branch = o.branch
        horizon = int(self.read("horizon", 1))
        refused = self._refused(belief)

        def decide(refused: frozenset[MoveKey]) -> Decision:
            return plan_branch(belief, o.planner, branch, horizon=horizon,
                               rng=self.ctx.node_rng(self), threshold=o.threshold,
                               max_horizon=o.max_horizon, target_outcome=o.target_outcome,
                               max_categorized=o.max_categorized,
                               categorize_cost=self._categorize_cost(o), refused=refused,
                               pomcp={"simulations": o.pomcp_simulations,
                                      "particles": o.pomcp_particles})

        d = decide(refused)
        if d.action is None and branch == "fallback" and any(k[0] == TAKE for k in refused):
            # Nothing else is left: the objects the robot could not take are tried again
            # (their other moves; the moves refused themselves stay out), rather than
            # giving up with moves it has not tried.
            d = decide(frozenset(k for k in refused if k[0] != TAKE))
        self._count(d, horizon)
        action = d.action
        if action is None:
            self.write("plan_ready", False)
            reasons = {"first": "something is categorized already (or nothing to categorize)",
                       "threshold": "no cell's P_Y exceeds the threshold",
                       "gain": f"no action with positive gain at horizon {horizon}",
                       "fallback": "no valid moves"}
            return self.fail(reasons[branch])
        self.write("action_kind", action.kind)
        self.write("action_target", action.target(belief.state))
        self.write("action_gain", d.gain)
        self.write("plan_ready", True)
        self._log(belief, d)
        return Status.SUCCESS

    def _refused(self, belief: ContextualBelief) -> frozenset[MoveKey]:
        """The moves the robot refused or failed so far, as :meth:`SearchState.move_key`s.

        Read from ``failed_targets`` (every primitive failure with its slot and target).
        A new failure is resolved to the object then at its source cell, once, by the
        first ``plan_search`` to see it, and kept in ``refused_moves`` so every branch
        agrees: the object and the place, not the cells alone, make the move (the same
        object moved elsewhere, or another object in that place, may be tried).
        An object the robot could not take at all (a failure ``about`` the object) is
        refused every relocate and remove from its cell until one of the objects that
        were in the way (``blocked_by``) has moved, or, when the failure names none, until
        the robot next moves something."""
        records = [r for r in self.read("failed_targets", None) or () if isinstance(r, dict)]
        memory = self.read("refused_moves", None)
        if not isinstance(memory, dict):
            memory = {"failures": 0, "moves": [], "objects": []}
        moves = [list(m) for m in memory.get("moves", [])]
        objects = [list(o) for o in memory.get("objects", [])]
        seen = int(memory.get("failures", 0))
        epoch = sum(1 for c in self.ctx.run.calls
                    if c.outcome == "success" and c.slot in (*MOVE_SLOTS, "push"))
        if len(records) > seen:
            for record in records[seen:]:
                for key in failed_move_keys(belief.state, record):
                    if key[0] == TAKE:
                        # the blocker's label, to see when it has moved
                        blocker = belief.state.occupants.get(key[3], "") if key[3] >= 0 else ""
                        objects.append([key[1], key[2], epoch, key[3] if blocker else -1,
                                        blocker])
                    elif list(key) not in moves:
                        moves.append(list(key))
            self.write("refused_moves", {"failures": len(records), "moves": moves,
                                         "objects": objects})
            self.ctx.run.metrics["refused_moves"] = len(moves)
            self.ctx.run.metrics["refused_objects"] = len(objects)
        keys = {(str(k), str(label), int(a), int(b)) for k, label, a, b in moves}
        occupants = belief.state.occupants
        refusals: dict[tuple[str, int], list[tuple[int, bool]]] = {}
        for label, src, at, cell, blocker in objects:
            # (the blocker's cell, whether it is still in the way)
            still = at == epoch if int(cell) < 0 else occupants.get(int(cell)) == blocker
            refusals.setdefault((str(label), int(src)), []).append((int(cell), still))
        for (label, src), blockers in refusals.items():
            if all(still for _, still in blockers):  # lifted once any of them has moved
                keys |= {(TAKE, label, src, cell) for cell, _ in blockers}
        return frozenset(keys)

    def _categorize_cost(self, o: PlanSearchParams) -> float:
        price = o.time_cost
        if price == 0.0:
            return 0.0
        seconds = o.categorize_seconds
        if seconds is None:
            seconds = categorizer_seconds(self.ctx.primitives.get("categorize"))
        return price * float(seconds)

    def _count(self, d: Decision, horizon: int) -> None:
        m = self.ctx.run.metrics
        ms = 1000.0 * d.seconds
        m["planning_ms"] = m.get("planning_ms", 0.0) + ms
        m["lbp_solves"] = m.get("lbp_solves", 0) + d.solves
        # a decision's time: every branch and horizon tried since the last decision
        so_far = float(self.read("decision_ms", 0.0)) + ms
        if d.action is None:
            self.write("decision_ms", so_far)
            return
        self.write("decision_ms", 0.0)
        m["decisions"] = m.get("decisions", 0) + 1
        m["horizon_raises"] = m.get("horizon_raises", 0) + horizon - 1
        m[f"branch_{d.branch}"] = m.get(f"branch_{d.branch}", 0) + 1
        m["max_decision_ms"] = max(m.get("max_decision_ms", 0.0), so_far)

    def _log(self, belief: ContextualBelief, d: Decision) -> None:
        recorder = self.ctx.recorder
        if not recorder.enabled:
            return
        state = belief.state
        assert d.action is not None
        lines = [f"[{d.branch}, horizon {d.horizon}] {d.action.describe(state)}  "
                 f"gain {d.gain:.4f}"]
        for a in d.alternatives:
            lines.append(f"    {a.describe(state):28s} gain {a.gain:.4f}")
        if len(d.actions) > 1:
            lines.append("plan: " + " ; ".join(a.describe(state) for a in d.actions))
        if d.fallbacks:
            lines.append(f"inference: {d.fallbacks} of {d.solves} solves did not converge "
                         f"with loopy BP (damped retry or Gibbs; run total "
                         f"{belief.solver.stats.as_metrics()})")
        recorder.text("world/plan/text", "\n".join(lines))
        recorder.scalar("metrics/plan_gain", d.gain)
        recorder.scalar("metrics/horizon", d.horizon)
        recorder.image("world/plan/action", action_image(belief, d.action.kind, d.action.cells))


@register_node(
    "target_visible",
    reads=("belief",),
    doc="SUCCESS once the contextual belief has seen the target object.",
)
class TargetVisible(Node):
    def update(self) -> Status:
        belief = _contextual(self)
        if belief is None:
            return self.fail(NO_BELIEF)
        if belief.target_visible:
            return Status.SUCCESS
        return self.fail(f"target not seen; {len(belief.state.unseen_cells())} cells unseen, "
                         f"H(Y) = {belief.entropy:.3f}")


@register_node(
    "learn_categories",
    reads=("belief", "last_outcome"),
    writes=("belief",),
    doc="Fold the categorizer's answer (the categorize primitive's outcome) into the belief.",
)
class LearnCategories(Node):
    def update(self) -> Status:
        belief: Any = self.read("belief", None)
        contextual = as_contextual(belief)
        if contextual is None:
            return self.fail(NO_BELIEF)
        outcome = self.read("last_outcome", None)
        categories = outcome.get("categories") if isinstance(outcome, dict) else None
        if not categories:
            return self.fail("the last outcome holds no categories")
        try:
            new = belief.with_categories(categories)
        except KeyError as exc:
            return self.fail(f"cannot learn {categories}: {exc}")
        self.write("belief", new)
        inner = as_contextual(new)
        if inner is not None:
            count_inference(self, inner)
        m = self.ctx.run.metrics
        m["categorized_objects"] = m.get("categorized_objects", 0) + len(categories)
        m["categorize_latency_s"] = m.get("categorize_latency_s", 0.0) + \
            float(outcome.get("latency_s", 0.0))
        m["categorize_cost"] = m.get("categorize_cost", 0.0) + float(outcome.get("cost", 0.0))
        log = getattr(new, "log_to", None)
        if callable(log):
            log(self.ctx.recorder)
        return Status.SUCCESS


