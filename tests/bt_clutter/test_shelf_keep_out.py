"""What placement rules keep out of (issue 23 item 2): every rule set, the last resort's
included, a neighbour's face with the camera's sight margin and the target's poses; the
preferences (a push-only object's push room) only until the last resort."""

from __future__ import annotations

import numpy as np
from shelf_beliefs import EYE
from shelf_beliefs import box as _box
from shelf_beliefs import synthetic_belief as _belief

from bt_clutter.domain.shelf import SHELF
from bt_clutter.planners.shelf import SearchParams, SearchProblem, keep_out, thesis_rules
from bt_clutter.planners.shelf.step import (
    DROPPED_BY_THE_LAST_RESORT,
    KEPT_BY_EVERY_RULE_SET,
    walled_in,
)

Z = SHELF.support_z


def _places(problem: SearchProblem, i: int) -> tuple[np.ndarray, np.ndarray]:
    d = [k for k in problem.dest.of_object[i] if problem.dest.kind[k] == "pick"]
    return problem.dest.lo[d], problem.dest.hi[d]


def test_a_place_keeps_the_sight_margin_from_a_neighbours_face_edges():
    """A juice box to place, a pot too wide to grasp behind in the middle row (its grasp
    path no rule to keep out of; its push room aside here): with a sight margin no place
    comes within it of the lines of sight to the pot's face edges (the camera loses a strip
    beside each foreground edge, and the pot seen narrower is planned as another object);
    without, some places do; the last resort keeps the margin."""
    juice = _box(0, [0.52, -0.22, Z], [0.57, -0.155, Z + 0.17])
    pot = _box(1, [0.62, 0.0, Z], [0.71, 0.09, Z + 0.14])
    belief = _belief([juice, pot], lambda c: c[:, 0] < 0.61)
    face = keep_out.edge_face(pot)
    margin = SearchParams.of().placement.sight_margin
    assert margin > 0.0

    def near_edges(params: SearchParams) -> int:
        problem = SearchProblem.build(belief, params, seed=0)
        assert not problem.graspable[1]
        lo, hi = _places(problem, 0)
        assert len(lo) > 5
        return int(keep_out.hides(EYE, face, lo, hi, margin).sum())

    params = SearchParams.of(k_t=300, k_v=200).updated(keep_push_room=False)
    assert near_edges(params.updated(sight_margin=0.0)) > 0
    assert near_edges(params) == 0
    assert near_edges(thesis_rules(params)) == 0


def test_a_place_keeps_out_of_a_push_only_objects_push_room():
    """A cereal box too wide to grasp in the middle row, pushable both ways: no place of the
    tea box in front stands in, or hides the front of, its shortest pushes (its push paths
    are its grasp paths); without the rule some do; the last resort keeps it."""
    tea = _box(0, [0.52, -0.25, Z], [0.58, -0.19, Z + 0.14])
    cereal = _box(1, [0.62, -0.06, Z], [0.68, 0.06, Z + 0.22])
    belief = _belief([tea, cereal], lambda c: (c[:, 0] < 0.61) | (np.abs(c[:, 1]) > 0.065))
    params = SearchParams.of(k_t=300, k_v=200)
    problem = SearchProblem.build(belief, params, seed=0)
    assert not problem.graspable[1]
    assert any(problem.dest.kind[d] == "push" for d in problem.dest.of_object[1])
    p = params
    room = keep_out.push_room(cereal, problem.hands[1], p.push.min_push, p.placement.clearance,
                              Z, belief.voxels.grid.size, problem._push_with)

    def in_the_room(params: SearchParams) -> int:
        pr = SearchProblem.build(belief, params, seed=0)
        lo, hi = _places(pr, 0)
        assert len(lo) > 5
        rects = np.stack([lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]], axis=1)
        return int(keep_out.spoils_push_room(EYE, room, lo, hi, rects,
                                             params.placement.sight_margin).sum())

    assert in_the_room(params.updated(keep_push_room=False)) > 0
    assert in_the_room(params) == 0
    # A preference, like keep_pushes_reversible: in a crowded shelf it can leave no place.
    assert not thesis_rules(params).placement.keep_push_room


def _setting(params: SearchParams, name: str) -> object:
    return next(getattr(g, name) for g in vars(params).values() if hasattr(g, name))


def test_the_last_resort_drops_only_preferences():
    """Every setting that keeps what the search learned is the same under the last resort;
    only the named preferences change."""
    params = SearchParams.of(object_clearance=0.05)
    lenient = thesis_rules(params)
    for name in KEPT_BY_EVERY_RULE_SET:
        assert _setting(lenient, name) == _setting(params, name), name
    changed = {name for g in ("sampling", "placement", "push", "hand", "tray", "refusals")
               for name, value in vars(getattr(params, g)).items()
               if vars(getattr(lenient, g))[name] != value}
    assert changed <= set(DROPPED_BY_THE_LAST_RESORT)
    assert lenient.placement.place_clearance == params.placement.min_object_clearance


def test_no_place_overlaps_a_target_pose_sample():
    """Places go onto seen-free space only, and target poses never overlap it: under every
    rule set (the thesis' free state of the last resort too) no place covers a sample."""
    tea = _box(0, [0.52, -0.03, Z], [0.58, 0.03, Z + 0.14])
    belief = _belief([tea], lambda c: c[:, 0] < 0.60)
    params = SearchParams.of(k_t=500, k_v=100)
    for rules in (params, thesis_rules(params), thesis_rules(params).updated(
            seen_free_stays_free=False)):
        problem = SearchProblem.build(belief, rules, seed=0)
        lo, hi = _places(problem, 0)
        assert len(lo) and problem.k > 0
        half = min(rules.sampling.target_size[:2]) / 2.0
        xy = problem.poses[:, :2]
        inside = ((xy[:, None, 0] > lo[None, :, 0] - half) & (xy[:, None, 0] < hi[None, :, 0] + half)
                  & (xy[:, None, 1] > lo[None, :, 1] - half)
                  & (xy[:, None, 1] < hi[None, :, 1] + half))
        # A sample centre within its least half-size of a place: its footprint meets the box.
        assert not inside.any()


def test_an_object_walled_in_by_one_with_no_move_is_not_kept_movable():
    """A cereal box with no room to push it (nothing beside it seen free) hides a can: the
    can is walled in for good (walled_in), so the last resort's second round may place the
    tea box in the can's grasp path, the only free space; the first rounds never do."""
    cereal = _box(0, [0.52, -0.06, Z], [0.58, 0.06, Z + 0.22])
    can = _box(1, [0.61, -0.02, Z], [0.674, 0.044, Z + 0.13])
    tea = _box(2, [0.52, 0.17, Z], [0.58, 0.23, Z + 0.14])
    belief = _belief([cereal, can, tea], lambda c: (c[:, 0] < 0.51) & (np.abs(c[:, 1]) < 0.16))
    params = thesis_rules(SearchParams.of(k_t=300, k_v=400))
    problem = SearchProblem.build(belief, params, seed=0)
    assert not problem.graspable[0] and not any(
        problem.dest.first_ok[d] for d in problem.dest.of_object[0])
    assert problem.hidden_by[1] & problem.bits[0]
    unruled = SearchProblem.build(belief, params.updated(keep_others_movable=False), seed=0)
    assert walled_in(problem, unruled) == (1,)

    def in_the_cans_path(p: SearchProblem) -> int:
        d = [k for k in p.dest.of_object[2] if p.dest.kind[k] == "pick"]
        return int(p.dest.blocks_access[d, 1].sum()) if d else 0

    assert in_the_cans_path(problem) == 0
    freed = SearchProblem.build(belief, params.updated(unprotected=(1,)), seed=0)
    assert in_the_cans_path(freed) > 0


def test_a_push_only_box_with_an_unseen_rim_can_be_pushed():
    """With depth noise a camera loses a strip beside every edge: a cereal box whose sides
    show 3 cm of unseen columns on a shelf otherwise seen free is still pushable (the push
    front skips EDGE_DROPOUT)."""
    cereal = _box(0, [0.52, -0.06, Z], [0.58, 0.06, Z + 0.22])
    belief = _belief([cereal], lambda c: ~((np.abs(c[:, 1]) < 0.09) & (c[:, 0] > 0.51)))
    problem = SearchProblem.build(belief, SearchParams.of(k_t=300, k_v=50), seed=0)
    assert not problem.graspable[0]
    assert any(problem.dest.kind[d] == "push" for d in problem.dest.of_object[0])
