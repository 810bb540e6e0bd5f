"""The shelf planner keeps the holding tray for what has no place as good, and keeps places
clear of grasp paths by the landing margin (issue 23, crowded shelves): pure planner tests
on synthetic beliefs."""

from __future__ import annotations

import numpy as np
from shelf_beliefs import box, synthetic_belief

from bt_clutter.domain.shelf import SHELF
from bt_clutter.geometry.shelf import box_rects, rects_overlap
from bt_clutter.planners.shelf import REMOVE, SearchParams, SearchProblem, search_exhaustive

Z = SHELF.support_z


def _front_box(free_fn) -> SearchProblem:
    """One tea box at the front, the space its shadow hides unseen, free where ``free_fn``
    says; two free tray slots."""
    front = box(0, [0.52, -0.03, Z], [0.58, 0.03, Z + 0.14])
    belief = synthetic_belief([front], free_fn)
    return SearchProblem.build(belief, SearchParams.of(k_t=800, k_v=30, tray_slots=2,
                                                       tray_slot_cost=0.02), seed=0)


def _shadow_free(c: np.ndarray) -> np.ndarray:
    """Seen free everywhere but in the front box's shadow (a wedge behind it)."""
    return ~((c[:, 0] > 0.52) & (np.abs(c[:, 1]) < 0.03 * c[:, 0] / 0.52 + 0.01))


def test_a_place_in_front_of_no_hidden_space_is_taken_before_a_remove():
    problem = _front_box(_shadow_free)
    ds, gains, _ = problem._single(0)
    remove = next(j for j, d in enumerate(ds) if problem.dest.kind[d] == REMOVE)
    clean = [j for j, d in enumerate(ds) if problem.dest.kind[d] == "pick"
             and not problem.dest.walls_hidden[d]]
    assert clean  # beside the shadow, seen free behind
    plan = problem.best_plan(1)
    assert plan.moves[0].kind == "pick"
    assert plan.revealed >= gains[remove] - problem.slot_cost  # as good, within a slot's worth
    # Without what a tray slot is worth (the default), the remove (listed first) wins.
    spent = SearchProblem.build(problem.belief, problem.params.updated(tray_slot_cost=0.0),
                                seed=0)
    assert spent.best_plan(1).moves[0].kind == REMOVE
    # The exhaustive reference scores plans the same way.
    for h in (1, 2):
        assert search_exhaustive(problem, h).revealed == problem.best_plan(h).revealed


def test_a_place_in_front_of_hidden_space_does_not_take_the_removes_turn():
    """Only the strip in front of the shelf is seen free: every place stands in front of
    unseen space, in the grasp path of what may stand there, so the box goes to the tray."""
    problem = _front_box(lambda c: c[:, 0] < 0.51)
    picks = [d for d in problem.dest.of_object[0] if problem.dest.kind[d] == "pick"]
    assert picks and problem.dest.walls_hidden[picks].all()
    assert (problem.spends[picks] == 1.0).all()
    assert problem.best_plan(1).moves[0].kind == REMOVE


def test_places_keep_the_landing_margin_from_grasp_paths_where_they_can():
    """A tea box and a can beside it in the front row: the tea box's places keep
    ``landing_margin`` from the can's grasp path (a box lands a centimetre or two off plan
    and is perceived afresh), since it has places that do."""
    tea = box(0, [0.52, -0.03, Z], [0.58, 0.03, Z + 0.14])
    can = box(1, [0.52, 0.12, Z], [0.584, 0.184, Z + 0.13])
    belief = synthetic_belief([tea, can], lambda c: c[:, 0] < 0.51)
    problem = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50), seed=0)
    picks = [d for d in problem.dest.of_object[0] if problem.dest.kind[d] == "pick"]
    assert picks
    margin = problem.params.placement.landing_margin
    rects = box_rects(problem.dest.lo[picks], problem.dest.hi[picks])
    assert not rects_overlap(rects, problem.access_rects[1], margin).any()
    # Without a margin the same sampling also keeps places closer to the can's path.
    loose = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50, landing_margin=0.0),
                                seed=0)
    near = [d for d in loose.dest.of_object[0] if loose.dest.kind[d] == "pick"]
    assert rects_overlap(box_rects(loose.dest.lo[near], loose.dest.hi[near]),
                         loose.access_rects[1], margin).any()
    assert not rects_overlap(box_rects(loose.dest.lo[near], loose.dest.hi[near]),
                             loose.access_rects[1]).any()
