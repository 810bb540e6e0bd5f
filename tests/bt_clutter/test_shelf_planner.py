"""The shelf planner (thesis 3.4.1 planning b-f): samples, gain against brute force, search."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pybullet as p
import pytest
from shelf_beliefs import EYE, synthetic_belief
from shelf_beliefs import box as _box

from bt_clutter.beliefs.shelf import (
    FREE,
    Move,
    ObjectBox,
    ShelfBelief,
    VoxelBelief,
    VoxelGrid,
)
from bt_clutter.domain.shelf import FRONT_HAND, PITCHED_HAND, SHELF
from bt_clutter.geometry.shelf import FrontReach, box_rects, rects_overlap
from bt_clutter.perception.shelf import perceive as shelf_perceive
from bt_clutter.perception.shelf import shelf_params
from bt_clutter.planners.shelf import (
    NO_MOVES,
    NOT_HERE,
    REMOVE,
    REPLACE,
    WALL,
    SearchParams,
    SearchProblem,
    TrayItem,
    plan_step,
    search_exhaustive,
    target_lattice,
    thesis_rules,
)
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import generate_shelf_scene


def perceive(observation, previous=None):
    """The shelf pipeline with its parameters filled and the RANSAC seed of these tests."""
    return shelf_perceive(observation, previous, **shelf_params(seed=0))




@pytest.fixture(scope="module")
def belief() -> ShelfBelief:
    with ShelfWorld(generate_shelf_scene(n_objects=5, target_depth=1, seed=0)) as world:
        return perceive(world.observe())


@pytest.mark.sim
def test_target_samples_are_valid(belief):
    params = SearchParams.of(k_t=3000, k_v=10)
    problem = SearchProblem.build(belief, params, seed=1)
    assert 1000 < problem.k <= 3000
    grid = belief.voxels.grid
    lattice = target_lattice(params.sampling.target_size, params.sampling.target_points, grid.size)
    state = belief.voxels.state
    for x, y, yaw in problem.poses[::97]:
        c, s = math.cos(yaw), math.sin(yaw)
        pts = np.column_stack([x + c * lattice[:, 0] - s * lattice[:, 1],
                               y + s * lattice[:, 0] + c * lattice[:, 1],
                               belief.support_z + lattice[:, 2]])
        idx = grid.index(pts)
        assert (idx >= 0).all()  # inside the planning box
        assert (state[idx] != FREE).all()  # no point in known-free space
        assert pts[:, 2].min() >= belief.support_z  # standing on the support, upright
        assert pts[:, 2].max() <= belief.support_z + params.sampling.target_size[2]
    # None is in view already (those are where the target is not).
    assert ((problem.msv == 0).sum(axis=1) < params.gain.min_visible).all()


def test_no_hidden_space_means_target_not_here():
    everything_free = synthetic_belief([], lambda c: np.ones(len(c), dtype=bool))
    plan, _ = plan_step("adaptive", everything_free, 1, SearchParams.of(k_t=500), np.random.default_rng(0))
    assert plan.exhausted and plan.reason == NOT_HERE and plan.samples == 0


def _occluded_by_pybullet(points: np.ndarray, boxes: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Independent oracle: pybullet ray casts from the eye against the boxes."""
    cid = p.connect(p.DIRECT)
    try:
        for lo, hi in boxes:
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=((hi - lo) / 2).tolist(),
                                           physicsClientId=cid)
            p.createMultiBody(0, shape, basePosition=((lo + hi) / 2).tolist(), physicsClientId=cid)
        out = []
        for i in range(0, len(points), 5000):
            chunk = points[i:i + 5000]
            out += [h[0] >= 0 for h in p.rayTestBatch([EYE.tolist()] * len(chunk), chunk.tolist(),
                                                        physicsClientId=cid)]
        return np.array(out)
    finally:
        p.disconnect(physicsClientId=cid)


@pytest.mark.sim
def test_gain_of_a_hand_built_move_against_brute_force():
    """One box in front, its shadow hidden; moving it aside reveals what it hid, less what the
    box hides at its destination. The planner's count equals ray casts one point at a time."""
    front = _box(0, (0.50, -0.06, SHELF.support_z), (0.56, 0.0, SHELF.support_z + 0.16))
    other = _box(1, (0.50, 0.12, SHELF.support_z), (0.56, 0.18, SHELF.support_z + 0.16))
    objects = [front, other]

    def seen_free(centres: np.ndarray) -> np.ndarray:
        boxes = [(o.lo, o.hi) for o in objects]
        return ~_occluded_by_pybullet(centres, boxes)

    belief = synthetic_belief(objects, seen_free)
    params = SearchParams.of(k_t=1500, k_v=12)
    problem = SearchProblem.build(belief, params, seed=3)
    assert problem.k > 500
    assert problem.movable_now()[0]
    ds, gains, _ = problem._single(0)
    assert len(ds) >= 5
    centres = problem.centers[problem.sv]  # (k, P, 3): each sample point at its voxel's centre
    for j in (0, len(ds) // 2, len(ds) - 1):
        d = int(ds[j])
        boxes = [(problem.dest.lo[d], problem.dest.hi[d]), (other.lo, other.hi)]
        hidden = _occluded_by_pybullet(centres.reshape(-1, 3), boxes).reshape(problem.k, -1)
        brute = int(((~hidden).sum(axis=1) >= params.gain.min_visible).sum())
        assert gains[j] == brute


@pytest.mark.sim
def test_fast_searches_equal_exhaustive_search(belief):
    # (k_v 20: the arm's band keeps most places in front of the deep objects free.)
    problem = SearchProblem.build(belief, SearchParams.of(k_t=400, k_v=20), seed=2)
    assert problem.movable_now().sum() >= 2
    for horizon in (1, 2):
        fast = problem.best_plan(horizon)
        slow = search_exhaustive(problem, horizon)
        assert fast.revealed == slow.revealed, horizon
        assert slow.evaluated >= fast.evaluated
    assert problem.best_plan(2).revealed >= problem.best_plan(1).revealed


@pytest.mark.sim
def test_moves_are_valid(belief):
    problem = SearchProblem.build(belief, SearchParams.of(k_t=2000, k_v=20), seed=4)
    plan = problem.best_plan(2)
    assert plan.moves and plan.gain > 0
    for i, m in enumerate(plan.moves):
        if i == 1:
            assert m.object != plan.moves[0].object  # no two consecutive moves of one object
        dlo, dhi = np.array(m.dest_lo), np.array(m.dest_hi)
        assert np.all(dlo[:2] >= belief.box_lo[:2]) and np.all(dhi[:2] <= belief.box_hi[:2])
        # The destination's footprint is known-free space (a push's overlaps where the
        # object stands now, and only its front third must be seen: behind, the object's
        # own shadow hides the space beside it).
        grid = belief.voxels.grid
        obj = belief.object(m.object)
        if m.kind == "push":
            dhi = dhi.copy()
            dhi[0] = dlo[0] + (dhi[0] - dlo[0]) / 3.0
        cells = grid.in_boxes(dlo[None] + [0, 0, grid.size], dhi[None]) & ~grid.in_boxes(
            obj.lo[None], obj.hi[None])
        assert (belief.voxels.state[cells] == FREE).mean() > 0.9
        if m.kind == "push":
            assert obj.width > problem.params.hand.level.max_grasp_width
            assert m.displacement[0] == pytest.approx(0.0)
            assert abs(m.displacement[1]) <= problem.params.push.max_push + 1e-9


@pytest.mark.sim
def test_same_seed_same_plan(belief):
    a = plan_step("adaptive", belief, 1, SearchParams.of(k_t=2000), np.random.default_rng(7))[0]
    b = plan_step("adaptive", belief, 1, SearchParams.of(k_t=2000), np.random.default_rng(7))[0]
    assert a.moves == b.moves and a.revealed == b.revealed


def test_lines_of_sight_match_a_point_by_point_slab_test():
    from bt_clutter.geometry.shelf import DIRECT_PAIRS, segments_hit_boxes

    rng = np.random.default_rng(0)
    pts = rng.uniform([0.42, -0.3, 0.62], [0.78, 0.3, 0.74], (3000, 3))
    lo = rng.uniform([0.45, -0.3, 0.62], [0.7, 0.25, 0.62], (80, 3))
    hi = lo + rng.uniform([0.03, 0.03, 0.1], [0.09, 0.12, 0.22], (80, 3))

    def one(point, a, b) -> bool:
        t0, t1 = 0.0, 1.0
        for k in range(3):
            d = point[k] - EYE[k]
            if abs(d) < 1e-12:
                if not a[k] <= EYE[k] <= b[k]:
                    return False
                continue
            u, v = sorted(((a[k] - EYE[k]) / d, (b[k] - EYE[k]) / d))
            t0, t1 = max(t0, u), min(t1, v)
        return t0 <= t1

    assert len(pts) * len(lo) > DIRECT_PAIRS  # the culled path
    got = segments_hit_boxes(EYE, pts, lo, hi)
    small = segments_hit_boxes(EYE, pts[:100], lo[:20], hi[:20])  # the direct path
    for i in range(0, 3000, 37):
        for j in range(80):
            assert got[i, j] == one(pts[i], lo[j], hi[j])
    assert (small == got[:100, :20]).all()


def _two_rows_belief() -> ShelfBelief:
    """A bottle in the front row and a can in the second, in different columns, with the
    space in front of both seen free."""
    front = _box(0, [0.52, 0.10, SHELF.support_z], [0.58, 0.16, SHELF.support_z + 0.21])
    deep = _box(1, [0.62, -0.14, SHELF.support_z], [0.684, -0.076, SHELF.support_z + 0.13])
    return synthetic_belief([front, deep], lambda c: c[:, 0] < 0.60)


def test_the_robots_reach_decides_what_is_movable_and_where_it_may_go():
    belief = _two_rows_belief()
    ys = np.linspace(-0.3, 0.3, 13)
    level = np.full(13, 0.60)
    shallow = FrontReach(ys, level, level, level, level)  # neither hand reaches the second row
    deep = FrontReach(ys, level, level, np.full(13, 0.75), np.full(13, 0.75))
    limited = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=20, reach=shallow), seed=0)
    assert limited.access_blockers[1] & WALL and not limited.access_blockers[0] & WALL
    assert all(m.object != 1 for m in limited.best_plan(2).moves)
    for d in limited.dest.of_object[0]:  # every place's grasp within the reach
        m = limited.move(int(d))
        assert m.dest_lo[0] + 0.02 <= 0.60 + 1e-9
    free = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=20, reach=deep), seed=0)
    assert not free.access_blockers[1] & WALL and len(free.dest.of_object[1]) > 0
    # The level hand where it reaches, the pitched one deeper (its housing nearer the fingers).
    assert free.hands[0] is FRONT_HAND and free.hands[1] is PITCHED_HAND
    assert free.access_rects[1][1, 2] == pytest.approx(0.62 + 0.02 - PITCHED_HAND.palm_behind)


@pytest.mark.sim
def test_places_are_reached_through_known_free_space_only(belief):
    """... or through where the carried object stood (it has left by then), with the hand
    the move is made with."""
    problem = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=20), seed=1)
    hands = {h.approach: h for h in (problem.params.hand.level, problem.params.hand.pitched)}
    x0 = float(belief.voxels.grid.lo[0])
    for i in range(len(problem.objects)):
        o = problem.objects[i]
        fm = problem._vacated(o)
        centre = np.array([[o.center[0] - 0.005, o.center[1] - 0.005, o.center[0] + 0.005,
                            o.center[1] + 0.005]])
        assert fm.free(centre)[0] and not problem.free_map.free(centre)[0]
        for d in problem.dest.of_object[i]:
            m = problem.move(int(d))
            if m.kind != "pick":
                continue
            hand = hands[m.approach]
            xg = m.dest_lo[0] + min(hand.grasp_depth, (m.dest_hi[0] - m.dest_lo[0]) / 2)
            y = (m.dest_lo[1] + m.dest_hi[1]) / 2
            if xg - hand.palm_behind > x0:
                assert fm.free(np.array([[x0, y - hand.palm_half_width, xg - hand.palm_behind,
                                          y + hand.palm_half_width]]))[0]


@pytest.mark.sim
def test_removes_to_the_tray_reveal_what_the_object_hid_and_hide_nothing(belief):
    thesis = SearchProblem.build(belief, SearchParams.of(k_t=600, k_v=6), seed=2)
    assert REMOVE not in thesis.dest.kind
    problem = SearchProblem.build(belief, SearchParams.of(k_t=600, k_v=6, tray_slots=2), seed=2)
    for o in np.flatnonzero(problem.movable_now()):
        ds, gains, _ = problem._single(int(o))
        removes = [j for j, d in enumerate(ds) if problem.dest.kind[d] == REMOVE]
        assert len(removes) == (1 if problem.graspable[o] else 0)
        for j in removes:
            bit = int(problem.bits[o])
            # Brute force: the object gone, nothing placed on the shelf.
            assert gains[j] == problem.revealed_by([], bit).sum() == gains.max()
            assert problem.dest.lo[ds[j]][1] < belief.box_lo[1]  # off the shelf, on the tray
    removed = [m for m in (problem.move(int(d)) for d in range(len(problem.dest.obj)))
               if m.kind == REMOVE]
    assert removed


@pytest.mark.sim
@pytest.mark.parametrize("slots", [0, 1, 2])
def test_fast_searches_equal_exhaustive_search_with_the_tray(belief, slots):
    # 0 free slots: the tray holds two objects, either of which a replace may put back.
    items = (TrayItem(0, (0.05, 0.065, 0.17)), TrayItem(1, (0.05, 0.06, 0.12)))
    problem = SearchProblem.build(belief, SearchParams.of(k_t=400, k_v=10, tray_slots=slots,
                                                       tray_items=items[: 2 - slots]), seed=2)
    assert (REPLACE in problem.dest.kind) == (slots == 0)
    fast, slow = problem.best_plan(2), search_exhaustive(problem, 2)
    assert fast.revealed == slow.revealed
    for plan in (fast, slow, search_exhaustive(problem, 3)):
        kinds = [m.kind for m in plan.moves]
        for k, kind in enumerate(kinds):  # a remove needs a slot free by then
            if kind == REMOVE:
                assert kinds[:k].count(REMOVE) < slots + kinds[:k].count(REPLACE)


def _deep_box_belief() -> ShelfBelief:
    """A 10 cm deep tea box in front of a can (hidden by it), and only the 9 cm strip in
    front of the shelf's objects seen free: no place on the shelf fits the tea box."""
    front = _box(0, [0.52, -0.03, SHELF.support_z], [0.62, 0.03, SHELF.support_z + 0.14])
    behind = _box(1, [0.65, -0.02, SHELF.support_z], [0.714, 0.044, SHELF.support_z + 0.13])
    return synthetic_belief([front, behind], lambda c: c[:, 0] < 0.51)


def test_a_full_tray_is_freed_by_a_replace_for_the_remove_that_reveals():
    belief = _deep_box_belief()
    small = (TrayItem(1, (0.05, 0.05, 0.12)),)  # what the robot put on slot 1
    full = SearchParams.of(k_t=800, k_v=20, tray_slots=0, tray_items=small)
    problem = SearchProblem.build(belief, full, seed=0)
    kinds = [problem.dest.kind[d] for d in problem.dest.of_object[0]]
    assert "pick" not in kinds and REMOVE in kinds  # no place fits the tea box
    assert problem.best_plan(1).moves == ()  # a remove needs a free slot, a replace gains nothing
    plan = problem.best_plan(2)
    assert [m.kind for m in plan.moves] == [REPLACE, REMOVE] and plan.gain > 0.3
    back, out = plan.moves
    assert back.object == 1 and out.object == 0  # the slot's object, then the tea box
    assert back.source_lo[2] == pytest.approx(problem.params.tray.tray_layout.top_z)
    assert back.dest_lo[2] == pytest.approx(SHELF.support_z) and back.dest_hi[0] < 0.51
    # Its box hides what it covers again: the pair's gain is brute force with it placed.
    d1, d2 = (next(d for d in problem.dest.of_object[i]
                   if replace(problem.move(int(d)), approach=m.approach, tray_slot=m.tray_slot) == m)
              for i, m in ((len(problem.objects), back), (0, out)))
    assert out.tray_slot == back.object  # the remove goes to the slot the replace freed
    bits = int(problem.bits[0] | problem.bits[len(problem.objects)])
    assert plan.revealed == problem.revealed_by([d1, d2], bits).sum()
    assert plan.revealed <= problem.revealed_by([], int(problem.bits[0])).sum()
    assert search_exhaustive(problem, 2).revealed == plan.revealed
    assert plan_step("adaptive", belief, 2, full, np.random.default_rng(0))[0].moves[0].kind == REPLACE
    # Without the tray's record nothing can be moved; with a free slot the remove comes first.
    stuck, _ = plan_step("adaptive", belief, 2, full.updated(tray_items=()), np.random.default_rng(0))
    assert stuck.exhausted and stuck.reason == NO_MOVES
    free = SearchProblem.build(belief, full.updated(tray_slots=1), seed=0)
    assert REPLACE not in free.dest.kind and free.best_plan(1).moves[0].kind == REMOVE


def _front_and_behind_belief() -> ShelfBelief:
    """A tea box in front of a can (hidden by it), the strip in front of both seen free."""
    front = _box(0, [0.52, -0.03, SHELF.support_z], [0.58, 0.03, SHELF.support_z + 0.14])
    behind = _box(1, [0.61, -0.02, SHELF.support_z], [0.674, 0.044, SHELF.support_z + 0.13])
    return synthetic_belief([front, behind], lambda c: c[:, 0] < 0.51)


def test_places_never_wall_in_a_hidden_object():
    belief = _front_and_behind_belief()
    walling = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50, keep_hidden_movable=False),
                                  seed=0)
    assert walling.hidden_by[1] and not walling.movable_now()[1]
    problem = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50), seed=0)

    def in_the_cans_path(p: SearchProblem) -> int:
        boxes = box_rects(p.dest.lo[p.dest.of_object[0]], p.dest.hi[p.dest.of_object[0]])
        return int(rects_overlap(boxes, p.access_rects[1]).any(axis=1).sum())

    assert in_the_cans_path(walling) > 0  # the thesis' places: many right in front of it
    assert in_the_cans_path(problem) == 0


def test_the_last_resort_never_walls_in_or_hides_a_seen_object():
    """Only the strip in front of a tea box and the can it hides is seen free, all of it in
    the can's grasp path: no place keeps the can movable. The last resort drops only the
    spacing preferences, so it does not put the tea box there either: the search stops."""
    belief = synthetic_belief(list(_front_and_behind_belief().objects),
                              lambda c: (c[:, 0] < 0.51) & (np.abs(c[:, 1]) < 0.12))
    strict = SearchParams.of(k_t=500, k_v=20).updated(thesis_last_resort=False)
    stopped, _ = plan_step("adaptive", belief, 2, strict, np.random.default_rng(0))
    assert stopped.exhausted and stopped.reason == NO_MOVES
    plan, problem = plan_step("adaptive", belief, 2, strict.updated(thesis_last_resort=True),
                              np.random.default_rng(0))
    assert plan.exhausted and not plan.moves
    lenient = thesis_rules(strict)
    assert lenient.placement.keep_others_movable and lenient.placement.keep_hidden_movable
    last = SearchProblem.build(belief, lenient, seed=0)
    assert not any(last.dest.blocks_access[d, 1] or last.dest.hides_face[d, 1]
                   for d in last.dest.of_object[0])


@pytest.mark.sim
def test_places_keep_clear_of_other_objects(belief):
    params = SearchParams.of(k_t=500, k_v=20)
    problem = SearchProblem.build(belief, params, seed=1)
    c = params.placement.object_clearance
    for i in range(len(problem.objects)):
        others = np.arange(len(problem.objects)) != i
        for d in problem.dest.of_object[i]:
            if problem.dest.kind[d] != "pick":
                continue
            rect = box_rects(problem.dest.lo[d], problem.dest.hi[d]) + np.array([[-c, -c, c, c]])
            assert not rects_overlap(rect, problem.box_rects[others]).any()


@pytest.mark.sim
def test_moves_the_robot_refused_are_not_proposed_again(belief):
    params = SearchParams.of(k_t=500, k_v=60, tray_slots=2)
    problem = SearchProblem.build(belief, params, seed=1)
    o = int(np.flatnonzero(problem.movable_now() & problem.graspable)[0])
    ds = problem.dest.of_object[o]
    place = next(problem.move(int(d)) for d in ds if problem.dest.kind[d] == "pick")
    remove = next(problem.move(int(d)) for d in ds if problem.dest.kind[d] == REMOVE)
    again = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=60, tray_slots=2,
                                                     refused=(place, remove)), seed=1)
    target = (np.array(place.dest_lo[:2]) + place.dest_hi[:2]) / 2
    kinds = [again.dest.kind[d] for d in again.dest.of_object[o]]
    assert REMOVE not in kinds and "pick" in kinds
    for d in again.dest.of_object[o]:
        centre = (again.dest.lo[d][:2] + again.dest.hi[d][:2]) / 2
        assert np.linalg.norm(centre - target) > params.refusals.refused_radius
    others = [i for i in range(len(again.objects)) if i != o]  # other objects keep theirs
    assert [len(again.dest.of_object[i]) for i in others] == [
        len(problem.dest.of_object[i]) for i in others]


def test_a_refusal_follows_its_object_re_perceived_deeper_not_its_neighbour():
    """A remove refused while only the front 4 cm of a box were seen: once the box is seen
    deeper its centre moved 5 cm, yet it is the same object; the neighbour is not."""
    deep = _box(0, [0.52, -0.03, SHELF.support_z], [0.66, 0.03, SHELF.support_z + 0.14])
    beside = _box(1, [0.52, 0.09, SHELF.support_z], [0.58, 0.15, SHELF.support_z + 0.14])
    belief = synthetic_belief([deep, beside], lambda c: c[:, 0] < 0.51)
    seen_then = Move(7, REMOVE, (0.52, -0.03, SHELF.support_z), (0.56, 0.03, SHELF.support_z + 0.14),
                     (0.29, -0.43, 0.62), (0.33, -0.37, 0.76))
    params = SearchParams.of(k_t=300, k_v=10, tray_slots=2, refused=(seen_then,))

    def removes(p: SearchParams) -> list[int]:
        problem = SearchProblem.build(belief, p, seed=0)
        return sorted(int(problem.dest.obj[d]) for d in range(len(problem.dest.obj))
                      if problem.dest.kind[d] == REMOVE)

    assert removes(params.updated(refused=())) == [0, 1]
    assert removes(params) == [1]  # the deeper box is the refused one; its neighbour is not
    assert removes(params.updated(refused_source_overlap=2.0)) == [0, 1]  # the centre alone
    # A source between two boxes belongs to the one it overlaps most, never to both.
    between = replace(seen_then, source_lo=(0.52, 0.025, SHELF.support_z),
                      source_hi=(0.58, 0.10, SHELF.support_z + 0.14))  # 7 % and 17 % overlap
    assert removes(params.updated(refused=(between,), refused_source_overlap=0.05)) == [0]
    # Perception merged the refused box with its neighbour: a wider box, another object.
    merged = _box(0, [0.52, -0.03, SHELF.support_z], [0.66, 0.10, SHELF.support_z + 0.14])
    wide = synthetic_belief([merged], lambda c: c[:, 0] < 0.51)
    problem = SearchProblem.build(wide, params.updated(max_grasp_width=0.2), seed=0)
    assert REMOVE in problem.dest.kind


def _wide_belief(objects: list[ObjectBox], free_fn) -> ShelfBelief:
    """Like :func:`synthetic_belief`, on the shelf's whole width (wall to wall, less 5 mm)."""
    lo = np.array([SHELF.front_x, SHELF.center_y - SHELF.half_width + 0.005, SHELF.support_z])
    hi = np.array([SHELF.back_x, SHELF.center_y + SHELF.half_width - 0.005,
                   SHELF.support_z + 0.12])
    grid = VoxelGrid.from_bounds(lo, hi, 0.01)
    occupied = grid.in_boxes(np.array([o.lo for o in objects]), np.array([o.hi for o in objects]))
    free = free_fn(grid.centers()) & ~occupied
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -SHELF.support_z]), SHELF.support_z, lo, hi, EYE,
                       objects, None, VoxelBelief(grid, free, occupied))


def _corner_box_belief(side: float = 1.0, gap: float = 0.12) -> ShelfBelief:
    """A cereal box (12 cm wide, push-only) in the front row of the outer column on
    ``side``, ``gap`` from the side wall; the front strip of the shelf seen free."""
    y_out = side * (SHELF.half_width - gap)
    y_in = y_out - side * 0.12
    box = _box(0, [0.52, min(y_in, y_out), SHELF.support_z],
               [0.58, max(y_in, y_out), SHELF.support_z + 0.22])
    return _wide_belief([box], lambda c: c[:, 0] < 0.60)


def test_pushes_never_strand_an_object_against_a_side_wall():
    belief = _corner_box_belief()
    wall_y = SHELF.center_y + SHELF.half_width
    hand = FRONT_HAND
    # The room the turned hand needs beside the box to push it back: its fingers at
    # push_pose's 5 mm gap, its wrist (the widest part) around them.
    need = 0.005 + hand.pusher_finger_half_width + hand.pusher_wrist_half_width

    def pushes(p: SearchProblem) -> list[Any]:
        return [p.move(int(d)) for d in p.dest.of_object[0] if p.dest.kind[d] == "push"]

    def stranded(m: Any) -> bool:
        return m.dest_hi[1] + need > wall_y + 1e-9

    thesis = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50,
                                                      keep_pushes_reversible=False), seed=0)
    assert any(stranded(m) for m in pushes(thesis))  # slid against the wall: stuck there
    problem = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50), seed=0)
    kept = pushes(problem)
    assert kept and not any(stranded(m) for m in kept)
    assert any(m.dest_hi[1] > m.source_hi[1] for m in kept)  # towards the wall, not too far
    assert any(m.dest_hi[1] < m.source_hi[1] for m in kept)  # and away from it


def test_a_push_takes_the_pitched_hand_where_only_that_reaches():
    """Near the -Y wall the level hand's wrist reaches no push start beside the box's outer
    side; the pitched hand does: the push away from the wall is planned with it."""
    belief = _corner_box_belief(side=-1.0, gap=0.07)
    ys = np.round(np.arange(-0.36, 0.3601, 0.01), 3)
    level = np.where(ys < -0.30, np.nan, 0.60)  # no level push start beyond y = -0.30
    pitched = np.full(len(ys), 0.65)
    reach = FrontReach(ys, level, level, pitched, pitched)
    problem = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50, reach=reach), seed=0)
    moves = [problem.move(int(d)) for d in problem.dest.of_object[0]]
    away = [m for m in moves if m.dest_lo[1] > m.source_lo[1]]
    assert away  # the hand starts at y = -0.29 - 1.75 cm: only the pitched hand reaches it
    level_only = FrontReach(ys, level, level, np.full(len(ys), np.nan), np.full(len(ys), np.nan))
    none = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=50, reach=level_only), seed=0)
    assert not any(m.dest_lo[1] > m.source_lo[1]
                   for m in (none.move(int(d)) for d in none.dest.of_object[0]))


def test_a_push_against_the_wall_is_the_last_resort():
    """A cereal box 6 cm from the side wall leaves the hand no room on its wall side, so
    it cannot be pushed inwards; a push towards the wall strands it there for good, but is
    the only move that reveals anything: plan_step takes it rather than give up."""
    belief = _corner_box_belief(gap=0.06)
    params = SearchParams.of(k_t=500, k_v=50)
    assert not SearchProblem.build(belief, params, seed=0).movable_now().any()
    off = params.updated(keep_pushes_reversible=False)
    assert SearchProblem.build(belief, off, seed=0).movable_now()[0]
    for planner in ("adaptive", "greedy"):
        plan, _ = plan_step(planner, belief, 2, params, np.random.default_rng(0), max_horizon=2)
        assert plan.gain > 0 and plan.moves and plan.stats.get("irreversible_pushes")
        assert all(m.kind == "push" and m.dest_lo[1] > m.source_lo[1] for m in plan.moves)


def test_a_push_may_strand_an_object_when_nothing_behind_it_is_in_reach():
    """Against the wall a box walls in only what the hand could grasp behind it: where the
    robot's reach ends just behind the box (a second-row box), pushes against the wall
    are planned like any other."""
    belief = _corner_box_belief(gap=0.06)  # front row, x 0.52-0.58
    ys = np.round(np.arange(-0.36, 0.3601, 0.01), 3)
    deep = np.full(len(ys), 0.70)
    shallow = np.full(len(ys), 0.60)  # grasps to 0.60 m: nothing behind the box
    params = SearchParams.of(k_t=500, k_v=50, reach=FrontReach(ys, deep, deep, deep, deep))
    assert not SearchProblem.build(belief, params, seed=0).movable_now().any()
    params = params.updated(reach=FrontReach(ys, shallow, deep, shallow, deep))
    problem = SearchProblem.build(belief, params, seed=0)
    moves = [problem.move(int(d)) for d in problem.dest.of_object[0]]
    assert moves and all(m.dest_lo[1] > m.source_lo[1] for m in moves)  # towards the wall


def _box_put_on_seen_free_belief() -> ShelfBelief:
    """A box the robot put into space seen free (its footprint seen empty before it came),
    and a second box, standing where it always stood, hiding what lies behind it."""
    placed = _box(0, (0.50, -0.20, SHELF.support_z), (0.56, -0.14, SHELF.support_z + 0.16))
    other = _box(1, (0.50, 0.10, SHELF.support_z), (0.56, 0.16, SHELF.support_z + 0.16))
    grid = VoxelGrid.from_bounds(np.array([SHELF.front_x, SHELF.center_y - 0.3, SHELF.support_z]),
                                 np.array([SHELF.back_x, SHELF.center_y + 0.3,
                                           SHELF.support_z + 0.12]), 0.01)
    centres = grid.centers()
    occupied = grid.in_boxes(np.array([placed.lo, other.lo]), np.array([placed.hi, other.hi]))
    behind_other = _occluded_by_pybullet(centres, [(other.lo, other.hi)])
    seen_free = ~behind_other & ~grid.in_boxes(np.array([other.lo]), np.array([other.hi]))
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -SHELF.support_z]), SHELF.support_z,
                       grid.lo, grid.hi, EYE, [placed, other], None,
                       VoxelBelief(grid, seen_free, occupied))


@pytest.mark.sim
def test_space_seen_free_stays_free_under_a_box_put_there():
    """The target does not move: no sample overlaps the placed box's footprint (seen free
    before the box came), so moving that box away reveals nothing. The thesis' free state
    counts its footprint as hidden, and every move of the box as a reveal."""
    belief = _box_put_on_seen_free_belief()
    params = SearchParams.of(k_t=1500, k_v=12)
    problem = SearchProblem.build(belief, params, seed=2)
    assert problem.k > 300
    seen_free = belief.voxels.seen_free
    assert not seen_free[problem.voxels.grid.index(problem.centers[problem.sv].reshape(-1, 3))].any()
    ds, gains, _ = problem._single(0)
    assert len(ds) >= 5 and (gains == 0).all()
    thesis = SearchProblem.build(belief, params.updated(seen_free_stays_free=False), seed=2)
    ds, gains, _ = thesis._single(0)
    assert len(ds) >= 5 and (gains > 0).mean() > 0.5


@pytest.mark.sim
def test_before_giving_up_a_box_put_on_seen_free_space_is_moved():
    """With nothing hidden but the placed box's footprint the search would stop; its last
    resort is the thesis' free state, where moving the box reveals its footprint."""
    belief = _box_put_on_seen_free_belief()
    seen_free = belief.voxels.seen_free | ~belief.voxels.occupied
    belief = replace(belief, objects=belief.objects[:1], voxels=replace(
        belief.voxels, seen_free=seen_free, occupied=belief.voxels.grid.in_boxes(
            np.array([belief.objects[0].lo]), np.array([belief.objects[0].hi]))))
    params = SearchParams.of(k_t=500, k_v=12)
    problem = SearchProblem.build(belief, params, seed=0)
    assert problem.k == 0
    plan, _ = plan_step("adaptive", belief, 2, params, np.random.default_rng(0))
    assert plan.gain > 0 and plan.stats.get("footprints_hidden") and plan.moves[0].object == 0



def test_while_the_tray_holds_anything_no_place_sweeps_it():
    """A place by the shelf's -Y front corner: the hand's 21 cm housing, in front of the
    shelf, reaches over the tray (fetch experiment n6-d2-s0 swept a tray object off)."""
    can = _box(0, [0.52, -0.12, SHELF.support_z], [0.57, -0.07, SHELF.support_z + 0.12])
    belief = synthetic_belief([can], lambda c: c[:, 0] < 0.58)
    params = SearchParams.of(k_t=300, k_v=200, tray_slots=0)
    tray = params.tray.tray_layout
    tray_rect = np.array([[tray.center_x - tray.half_x, tray.center_y - tray.half_y,
                           tray.center_x + tray.half_x, tray.center_y + tray.half_y]])

    def sweeping(problem: SearchProblem) -> int:
        return sum(1 for d in problem.dest.of_object[0] if problem.dest.kind[d] == "pick"
                   and rects_overlap(problem.dest.rects[d], tray_rect, 0.01).any())

    empty = SearchProblem.build(belief, params, seed=0)
    assert sweeping(empty) > 0  # places by the corner, while the tray is empty
    held = SearchProblem.build(belief, params.updated(
        tray_items=(TrayItem(1, (0.05, 0.05, 0.12)),)), seed=0)
    assert sweeping(held) == 0 and len(held.dest.of_object[0]) > 0
    # With a slot still free (no replace planned), the object on the tray is there all
    # the same (shelf experiment n7-d1-s14 swept a bottle off the tray this way).
    one_free = SearchProblem.build(belief, params.updated(
        tray_slots=1, tray_items=(TrayItem(1, (0.05, 0.05, 0.12)),)), seed=0)
    assert sweeping(one_free) == 0 and len(one_free.dest.of_object[0]) > 0
