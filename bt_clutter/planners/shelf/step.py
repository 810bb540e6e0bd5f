"""The tree's planning step on the shelf (what ``plan_shelf_search`` calls): the named
planner at the current horizon, the last resorts before the search gives up."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from bt_clutter.beliefs.shelf import ShelfBelief
from bt_clutter.planners.shelf.problem import SearchProblem
from bt_clutter.planners.shelf.settings import (
    NO_GAIN,
    NO_MOVES,
    NOT_HERE,
    PLANNERS,
    SearchParams,
    ShelfPlan,
)


def random_plan(problem: SearchProblem, rng: np.random.Generator) -> ShelfPlan:
    """Random baseline: one valid move drawn uniformly (its gain reported, not used)."""
    t0 = time.perf_counter()
    if problem.k == 0:
        return ShelfPlan((), 0.0, 0, 0, 1, exhausted=True, reason=NOT_HERE)
    movable = np.flatnonzero(problem.movable_items())
    options = [int(d) for o in movable for d in problem.dest.of_object[int(o)]
               if problem.dest.first_ok[d]]
    if not options:
        return ShelfPlan((), 0.0, 0, problem.k, 1, exhausted=True, reason=NO_MOVES)
    d = options[int(rng.integers(len(options)))]
    o = int(problem.dest.obj[d])
    gain = int(problem.revealed_by([d], int(problem.bits[o])).sum())
    return problem._plan([d], gain, 1, 1, t0)


def thesis_rules(params: SearchParams) -> SearchParams:
    """``params`` for the last resort: only the preferences dropped (places as near other
    boxes as ``min_object_clearance``, pushes that strand an object against a side wall,
    places in a push-only object's push room). A place still never hides, or stands in the
    grasp path of, an object already seen or the target where it was seen, nor comes within
    ``sight_margin`` of the lines of sight to their faces (``keep_others_movable``,
    ``keep_hidden_movable``, ``sight_margin`` stay as set), and goes onto seen-free space
    only, where no target pose lies: a fallback keeps what the search has learned
    (:data:`KEPT_BY_EVERY_RULE_SET`)."""
    return params.updated(keep_pushes_reversible=False, keep_push_room=False,
                          object_clearance=params.placement.min_object_clearance,
                          thesis_last_resort=False)


# The settings no fallback changes (tests/bt_clutter/test_shelf_keep_out.py checks them).
KEPT_BY_EVERY_RULE_SET = ("keep_others_movable", "keep_hidden_movable", "sight_margin",
                          "min_object_clearance")
# The preferences the last resort drops (to min_object_clearance for object_clearance).
DROPPED_BY_THE_LAST_RESORT = ("object_clearance", "keep_pushes_reversible", "keep_push_room")


def walled_in(problem: SearchProblem, unruled: SearchProblem) -> tuple[int, ...]:
    """The objects hidden, or with their grasp path blocked (in ``problem``), by an object
    that has no move at all even where no place keeps others movable (``unruled``: the
    same belief, ``keep_others_movable`` off): none of them can be moved before that
    object can, so a place that keeps them movable keeps nothing. (An object stuck only
    because every place would wall another one in is not such a blocker.)"""
    n = len(problem.objects)
    dest = unruled.dest
    stuck = 0
    for k in range(n):
        if not any(bool(dest.first_ok[d]) for d in dest.of_object[k]):
            stuck |= int(problem.bits[k])
    return tuple(j for j in range(n)
                 if (int(problem.hidden_by[j]) | int(problem.access_blockers[j])) & stuck)


def plan_step(planner: str, belief: ShelfBelief, horizon: int, params: SearchParams,
              rng: np.random.Generator, max_horizon: int = 2) -> tuple[ShelfPlan, SearchProblem]:
    """One planning step for the tree (:func:`_plan_once`). With ``seen_free_stays_free``,
    a step that would end the search plans once more on the thesis' free state (space
    under a box counts as free only once the box leaves): its gains are those of the
    boxes put onto space seen free, and moving such a box can still free a way to what
    it walls in. The search ends only when that finds nothing either."""
    plan, problem = _plan_once(planner, belief, horizon, params, rng, max_horizon)
    if not (plan.exhausted and params.sampling.seen_free_stays_free):
        return plan, problem
    alt, alt_problem = _plan_once(planner, belief, horizon,
                                  params.updated(seen_free_stays_free=False), rng, max_horizon)
    if alt.exhausted:
        return plan, problem
    return replace(alt, seconds=alt.seconds + plan.seconds,
                   stats={**alt.stats, "footprints_hidden": True}), alt_problem


def _plan_once(planner: str, belief: ShelfBelief, horizon: int, params: SearchParams,
               rng: np.random.Generator, max_horizon: int = 2) -> tuple[ShelfPlan, SearchProblem]:
    """One planning step for the tree: the named planner at the current horizon, and the
    problem it searched (its samples and movable objects, for recordings).

    ``adaptive``: the best plan at ``horizon``; below ``max_horizon`` a plan revealing
    less than ``min_gain`` of the samples comes back empty, so the tree raises the
    horizon (Algorithm 1 lines 12-14: the thesis' zero gain, here with a small
    threshold against slivers along shadow edges); at ``max_horizon`` any gain is
    taken and zero gain is ``exhausted``. ``greedy``: horizon 1, zero gain is final. ``random``: one random
    valid move. Every planner stops with ``target not here`` when no target pose is
    left, and with ``no valid moves`` when nothing can be moved.

    With ``keep_pushes_reversible``, a push that leaves its object against a side wall is
    a last resort (adaptive and greedy): planned only when, at the longest horizon (or
    with nothing else to move), no other plan reveals ``min_gain`` of the samples, and
    then only if it reveals more. With ``thesis_last_resort``, a step that would end the
    search (no gain at all there) plans once more with relaxed destination rules
    only (:func:`thesis_rules`: the spacing preferences dropped, never a place that hides or
    blocks a seen object); the search ends only when that finds no gain either.
    """
    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {PLANNERS}, got {planner!r}")
    problem = SearchProblem.build(belief, params, rng)
    if planner == "random":
        return random_plan(problem, rng), problem
    h = 1 if planner == "greedy" else int(horizon)
    plan = problem.best_plan(h)
    longest = planner == "greedy" or h >= max_horizon
    if (params.push.keep_pushes_reversible and plan.reason != NOT_HERE
            and plan.gain < params.gain.min_gain and (longest or plan.exhausted)
            and not problem.graspable.all()):
        # The last resort before giving up: pushes that leave an object against a side wall.
        bold = SearchProblem.build(belief, params.updated(keep_pushes_reversible=False), rng)
        alt = bold.best_plan(h)
        if alt.gain > plan.gain:
            plan = replace(alt, seconds=alt.seconds + plan.seconds, stats={
                **alt.stats, "irreversible_pushes": True})
            problem = bold
    if (params.gain.thesis_last_resort and plan.reason != NOT_HERE and plan.gain <= 0
            and (longest or plan.exhausted)):
        # Before giving up: without the spacing preferences (never re-hiding a seen object).
        rules = thesis_rules(params)
        lenient = SearchProblem.build(belief, rules, rng)
        alt = lenient.best_plan(h)
        walled = walled_in(lenient, SearchProblem.build(belief, rules.updated(
            keep_others_movable=False), rng)) if alt.gain <= 0 else ()
        if walled:
            # Objects walled in by one with no move at all: keeping them movable keeps
            # nothing, and in a full shelf their grasp paths are the only free space.
            lenient = SearchProblem.build(belief, rules.updated(unprotected=walled), rng)
            second = lenient.best_plan(h)
            alt = replace(second, seconds=second.seconds + alt.seconds)
        if alt.gain > 0:
            plan = replace(alt, seconds=alt.seconds + plan.seconds, stats={
                **alt.stats, "thesis_rules": True, "walled_in": len(walled)})
            problem = lenient
    if plan.exhausted:
        return plan, problem
    if plan.gain > 0 and (longest or plan.gain >= params.gain.min_gain):
        return plan, problem
    if longest:
        return ShelfPlan((), 0.0, 0, plan.samples, h, exhausted=True,
                         reason=NO_GAIN if planner == "greedy" else NO_MOVES,
                         seconds=plan.seconds, evaluated=plan.evaluated,
                         stats=plan.stats), problem
    # Not worth a move at this horizon: no plan, so the tree raises the horizon.
    return ShelfPlan((), plan.gain, plan.revealed, plan.samples, h, seconds=plan.seconds,
                     evaluated=plan.evaluated, stats=plan.stats), problem
