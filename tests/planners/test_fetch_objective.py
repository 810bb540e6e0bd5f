"""The search's fetch-aware objective (``fetch_weight``): samples revealed with their grasp
path clear count more. Pure geometry on hand-built beliefs (no pybullet)."""

from __future__ import annotations

import numpy as np
import pytest
from test_fetch_clearance import belief, box

from bt_clutter.planners.shelf import REMOVE, SearchParams, SearchProblem
from bt_clutter.planners.shelf.fetch_objective import SamplePaths

# A box too wide to grasp (push only) in front of hidden space, a graspable one beside it.
WIDE = box(0, 0.516, -0.10, 0.605, -0.01, 0.16)
OTHER = box(1, 0.52, 0.12, 0.58, 0.18, 0.16)


def _clear_revealed(problem: SearchProblem, d: int) -> int:
    """Samples destination ``d``'s move reveals with their grasp path clear after it."""
    o = int(problem.dest.obj[d])
    revealed = problem.revealed_by([d], int(problem.bits[o]))
    clear = SamplePaths.of(problem).clear_after(problem, o, np.array([d]))[:, 0]
    return int((revealed & clear).sum())


def _plan(weight: float, objects=(WIDE, OTHER), **settings):
    params = SearchParams.of(k_t=3000, k_v=40, fetch_weight=weight, **settings)
    problem = SearchProblem.build(belief(list(objects), None), params, 0)
    plan = problem.best_plan(1)
    (move,) = plan.moves
    d = next(int(d) for d in problem.dest.of_object[move.object]
             if problem.move(int(d)) == move)
    return problem, plan, d


def test_a_push_aside_reveals_most_but_leaves_the_pushed_box_in_the_paths_it_reveals():
    problem, plan, d = _plan(0.0)
    assert plan.moves[0].kind == "push" and plan.moves[0].object == WIDE.id  # the thesis' pick
    fetch_problem, fetch_plan, fd = _plan(1.0)
    assert fetch_plan.moves[0].object == OTHER.id  # it reveals less, every path it reveals clear
    assert _clear_revealed(fetch_problem, fd) > _clear_revealed(problem, d)
    assert fetch_plan.revealed < plan.revealed
    assert fetch_plan.gain >= fetch_problem.params.gain.min_gain  # still worth a move


def test_the_weight_only_reorders_moves_worth_a_move():
    # With min_gain above what a clear move reveals, the thesis' most-revealing move stays.
    _, plan, _ = _plan(1.0, min_gain=0.5)
    assert plan.moves[0].object == WIDE.id


def test_a_remove_clears_the_paths_behind_its_object():
    problem = SearchProblem.build(belief([OTHER], None),
                                  SearchParams.of(k_t=2000, k_v=40, tray_slots=1), 0)
    paths = SamplePaths.of(problem)
    behind = problem.poses[:, 1] > OTHER.lo[1] + 0.02
    behind &= problem.poses[:, 1] < OTHER.hi[1] - 0.02
    assert behind.any()
    assert (paths.blockers[paths.group[behind]] & 1).all()  # the box stands in their paths
    ds = problem.dest.of_object[0]
    clear = paths.clear_after(problem, 0, ds)
    removes = [j for j, d in enumerate(ds) if problem.dest.kind[d] == REMOVE]
    assert removes and clear[behind][:, removes].all()


def test_a_place_keeps_out_of_the_paths_to_where_the_target_may_still_be():
    problem, plan, d = _plan(1.0)
    o = plan.moves[0].object
    ds = problem.dest.of_object[o]
    _, gains, full = problem._single(o)
    clear, newly = SamplePaths.of(problem).after_move(problem, o, ds)
    saved, caused = (full & clear).sum(axis=0), (~full & newly).sum(axis=0)
    j = list(ds).index(d)
    # Places revealing and clearing as much exist that stand in the path of hidden samples
    # (in front of the space the wide box hides); the chosen one stands in the fewest.
    alike = (gains == gains[j]) & (saved == saved[j])
    assert caused[j] == caused[alike].min() < caused[alike].max()


def _best_score(problem: SearchProblem, costs) -> float:
    """Every single move and pair, one by one: the most samples revealed less place costs."""
    best = 0.0
    for o1 in np.flatnonzero(problem.movable_items()):
        for j, d1 in enumerate(problem.dest.of_object[int(o1)]):
            if not problem.dest.first_ok[d1]:
                continue
            first = problem.revealed_by([int(d1)], int(problem.bits[o1]))
            best = max(best, float(costs.score(np.array([first.sum()]),
                                               costs.of(int(o1))[j:j + 1])[0]))
            for o2 in np.flatnonzero(problem.movable_after(int(d1))):
                for k, d2 in enumerate(problem.dest.of_object[int(o2)]):
                    if not problem.compatible(int(d1), np.array([d2]))[0]:
                        continue
                    bits = int(problem.bits[o1] | problem.bits[o2])
                    both = (first | problem.revealed_by([int(d1), int(d2)], bits)).sum()
                    cost = costs.of(int(o1))[j] + costs.of(int(o2))[k]
                    best = max(best, float(costs.score(np.array([both]), np.array([cost]))[0]))
    return best


def _plan_score(problem: SearchProblem, plan, costs) -> float:
    done: list[int] = []
    cost = 0.0
    for m in plan.moves:
        o = next(i for i, ob in enumerate(problem.objects) if ob.id == m.object)
        ds = list(problem.dest.of_object[o])
        d = next(int(d) for d in ds if problem.move(int(d), done) == m)
        cost += float(costs.of(o)[ds.index(d)])
        done.append(d)
    return float(costs.score(np.array([plan.revealed]), np.array([cost]))[0])


def test_horizon_two_is_exact_for_revealed_less_place_costs():
    from bt_clutter.planners.shelf.fetch_objective import PlaceCosts

    behind = box(2, 0.62, -0.08, 0.68, -0.02, 0.16)
    for weight in (0.0, 1.0):
        params = SearchParams.of(k_t=600, k_v=8, fetch_weight=weight)
        problem = SearchProblem.build(belief([WIDE, OTHER, behind], None), params, 0)
        costs = PlaceCosts(problem, weight)
        plan = problem.best_plan(2)
        assert plan.moves
        assert _plan_score(problem, plan, costs) == pytest.approx(_best_score(problem, costs))
