"""Thesis chapter 4 experiments (Fig. 4.6, 4.7, Table 4.1): ``bt-clutter experiment contextual``.

Hundreds of searches would be slow through the YAML tree, so they run the same
parts directly: :func:`search_episode` is Algorithm 2's loop over the
contextual grid world, the ``contextual`` perception, the grid primitives
(``grid.relocate``, ``grid.remove``, ``grid.replace``, ``categorize.*``) and
the planners of :mod:`bt_clutter.planners.contextual` — what
``trees/contextual_search.yaml`` wires together (a test checks both take the
same actions on the same world).

A job (:class:`Job`) is one search: a world index, a planner and the
condition (grid size, object count, target depth, planner's context). Its
world comes from a seed derived from the experiment seed, the condition and
the index only, so every planner searches the same worlds for the same
targets (paired tests), and :func:`run_job` is a pure function of the job
returning one flat row. Summaries and figures are computed from the rows.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from bt_clutter.planners.contextual import (
    CONTEXTUAL,
    DEFAULT_MAX_HORIZON,
    DEFAULT_THRESHOLD,
    Decision,
    decide_adaptive,
)


@dataclass
class SearchResult:
    """How one search went: the planner's view plus ground truth at the end."""

    found: bool
    stop_reason: str  # target found | step limit | no valid moves | primitive failure: ...
    moves: int = 0  # relocate + remove + replace
    relocations: int = 0
    removals: int = 0
    replacements: int = 0
    categorize_actions: int = 0
    categorized_objects: int = 0
    steps: int = 0  # actions executed (moves + categorize actions)
    planning_seconds: float = 0.0
    max_decision_seconds: float = 0.0
    decisions: int = 0
    lbp_solves: int = 0
    horizon_raises: int = 0
    branches: dict[str, int] = field(default_factory=dict)
    service_seconds: float = 0.0
    service_cost: float = 0.0
    sim_seconds: float = 0.0
    entropy: list[float] = field(default_factory=list)  # H(Y) before each decision
    log: list[str] = field(default_factory=list)  # one line per action


def execute_action(world: Any, belief: Any, decision: Decision, primitives: dict[str, Any],
                   options: dict[str, dict[str, Any]] | None = None) -> tuple[Any, Any]:
    """Plan and run the decision's first action through its primitive; returns
    ``(primitive outcome, belief with any learnt categories)``."""
    action = decision.action
    assert action is not None
    state = belief.contextual.state
    prim = primitives[action.kind]
    plan = prim.plan(belief, action.target(state), **(options or {}).get(action.kind, {}))
    gen = prim.execute(world.robot, plan)
    outcome = None
    try:
        while True:
            next(gen)
    except StopIteration as done:
        outcome = done.value
    if action.kind == "categorize" and outcome:
        belief = belief.with_categories(outcome["categories"])
    return outcome, belief


def default_primitives(categorizer: str = "oracle") -> dict[str, Any]:
    from bt_clutter.primitives.categorize import CategorizeCloud, CategorizeOracle
    from bt_clutter.primitives.grid_relocate import GridRelocate
    from bt_clutter.primitives.grid_remove import GridRemove
    from bt_clutter.primitives.grid_replace import GridReplace

    cat = CategorizeCloud() if categorizer == "cloud" else CategorizeOracle()
    return {"categorize": cat, "relocate": GridRelocate(), "remove": GridRemove(),
            "replace": GridReplace()}


def search_episode(world: Any, planner: str, *, context: str = "default",
                   rng: np.random.Generator | None = None, threshold: float = DEFAULT_THRESHOLD,
                   max_horizon: int = DEFAULT_MAX_HORIZON, target_outcome: bool = False,
                   max_steps: int = 200, primitives: dict[str, Any] | None = None,
                   options: dict[str, dict[str, Any]] | None = None,
                   keep_log: bool = False) -> SearchResult:
    """Algorithm 2 on a contextual grid world: observe, decide (raising the horizon while
    nothing has gain), act through the primitives, until the target is visible."""
    from bt_clutter.perception.contextual import contextual_perception

    rng = rng if rng is not None else np.random.default_rng(0)
    prims = primitives or default_primitives()
    belief = contextual_perception(world.observe(), None, context=context)
    result = SearchResult(False, "")
    while True:
        if belief.contextual.target_visible:
            result.found, result.stop_reason = True, "target found"
            break
        if result.steps >= max_steps:
            result.stop_reason = "step limit"
            break
        cb = belief.contextual
        result.entropy.append(cb.entropy)
        d = decide_adaptive(cb, planner, h0=1, rng=rng, threshold=threshold,
                            max_horizon=max_horizon, target_outcome=target_outcome)
        result.decisions += 1
        result.planning_seconds += d.seconds
        result.max_decision_seconds = max(result.max_decision_seconds, d.seconds)
        result.lbp_solves += d.solves
        result.horizon_raises += d.horizon - 1
        result.branches[d.branch] = result.branches.get(d.branch, 0) + 1
        if d.action is None:
            result.stop_reason = "no valid moves"
            break
        if keep_log:
            alts = ", ".join(f"{a.describe(cb.state)} ({a.gain:.3f})" for a in d.alternatives)
            result.log.append(f"H(Y)={cb.entropy:.3f} [{d.branch}, h={d.horizon}] "
                              f"{d.action.describe(cb.state)} gain={d.gain:.3f} | {alts}")
        from bt_clutter.primitive import PrimitiveFailure

        try:
            _, belief = execute_action(world, belief, d, prims, options)
        except PrimitiveFailure as failure:
            result.stop_reason = f"primitive failure: {failure}"
            break
        result.steps += 1
        if d.action.kind == "categorize":
            result.categorize_actions += 1
            result.categorized_objects += len(d.action.cells)
        belief = contextual_perception(world.observe(), belief)
    m = world.metrics()
    result.moves = int(m["moves"])
    result.relocations = int(m["relocations"])
    result.removals = int(m["removals"])
    result.replacements = int(m["replacements"])
    result.service_seconds = float(m["service_seconds"])
    result.service_cost = float(m["service_cost"])
    result.sim_seconds = float(world.clock.now)
    return result


# --- jobs ----------------------------------------------------------------------------

PLANNER_ORDER = ("random", "move-only", "contextual-sc", "contextual-mc")


@dataclass(frozen=True)
class Job:
    """One search: which world (condition + index) and which planner."""

    index: int
    planner: str
    rows: int = 4
    cols: int = 5
    objects: int = 15
    depth: int = 1
    seed: int = 0
    world_context: str = "default"  # the prior the world is sampled from
    planner_context: str = "default"  # the prior the planner believes
    threshold: float = DEFAULT_THRESHOLD
    max_horizon: int = DEFAULT_MAX_HORIZON
    target_outcome: bool = False
    max_steps: int = 200
    tag: str = "main"  # which study the job belongs to

    @property
    def world_seed(self) -> int:
        """The same world for every planner and prior (paired comparisons)."""
        ss = np.random.SeedSequence([self.seed, self.rows, self.cols, self.objects, self.depth,
                                     self.index])
        return int(ss.generate_state(1)[0])

    @property
    def planner_seed(self) -> int:
        ss = np.random.SeedSequence([self.seed, 7, self.index, PLANNER_ORDER.index(self.planner)])
        return int(ss.generate_state(1)[0])

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


@lru_cache(maxsize=16)
def _world_spec(context: str, rows: int, cols: int, objects: int, depth: int, seed: int) -> Any:
    from bt_clutter.cooccurrence.context_file import load_context
    from bt_clutter.sim.contextual_grid import sample_spec

    return sample_spec(load_context(context), rows, cols, objects=objects, depth=depth, seed=seed)


def run_job(job: Job) -> dict[str, Any]:
    """Run one search; a flat row (job fields + outcome)."""
    from bt_clutter.cooccurrence.context_file import load_context
    from bt_clutter.sim.contextual_grid import ContextualGridWorld

    t0 = time.perf_counter()
    spec = _world_spec(job.world_context, job.rows, job.cols, job.objects, job.depth,
                       job.world_seed)
    world = ContextualGridWorld(spec, load_context(job.world_context))
    r = search_episode(world, job.planner, context=job.planner_context,
                       rng=np.random.default_rng(job.planner_seed), threshold=job.threshold,
                       max_horizon=job.max_horizon, target_outcome=job.target_outcome,
                       max_steps=job.max_steps)
    row = job.as_dict()
    row.update({
        "world_seed": job.world_seed, "target_category": spec.target_category,
        "gibbs_sweeps": spec.sweeps, "found": int(r.found), "stop_reason": r.stop_reason,
        "moves": r.moves, "relocations": r.relocations, "removals": r.removals,
        "replacements": r.replacements, "categorize_actions": r.categorize_actions,
        "categorized_objects": r.categorized_objects, "steps": r.steps,
        "decisions": r.decisions, "lbp_solves": r.lbp_solves,
        "horizon_raises": r.horizon_raises,
        "threshold_branch": r.branches.get("threshold", 0),
        "fallback_branch": r.branches.get("fallback", 0),
        "planning_ms": 1000.0 * r.planning_seconds,
        "max_decision_ms": 1000.0 * r.max_decision_seconds,
        "initial_entropy": r.entropy[0] if r.entropy else 0.0,
        "service_seconds": r.service_seconds, "service_cost": r.service_cost,
        "sim_seconds": r.sim_seconds, "wall_ms": 1000.0 * (time.perf_counter() - t0),
    })
    return row


__all__ = ["CONTEXTUAL", "Job", "SearchResult", "run_job", "search_episode"]
