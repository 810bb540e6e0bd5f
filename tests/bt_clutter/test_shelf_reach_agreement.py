"""The shelf planner and the shelf primitives agree on every move the planner proposes, and
its last resort keeps what the search has learned.

Over the shelf experiment's generated scenes (3-8 objects, the target behind one or
two), on beliefs built from the generated boxes (no pybullet: what the camera would
see free is the slab test from its eye), every candidate move of an object movable now
is checked by the primitive's own ``plan`` (the belief-side feasibility check it makes
before the arm moves): none may be refused, and the hand and tray slot the primitive
takes must be the planned ones. The reach model is hand-made and shaped like the
Panda's (the level hand reaches the first row, the pitched one deeper; the level hand
cannot serve tray slot 0), so removes need the pitched hand as in the issue's runs.
"""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief, VoxelBelief, VoxelGrid
from bt_clutter.domain.shelf import CAMERA_EYE, FRONT_HAND, SHELF, TRAY
from bt_clutter.geometry.shelf import (
    FrontReach,
    box_rects,
    grasp_rects,
    grasp_x,
    rects_overlap,
    segments_hit_boxes,
)
from bt_clutter.geometry.shelf_moves import move_path
from bt_clutter.planners.shelf import (
    REMOVE,
    REPLACE,
    SearchParams,
    SearchProblem,
    TrayItem,
    thesis_rules,
)
from bt_clutter.primitive import PrimitiveFailure
from bt_clutter.primitives._pick_place import PickPlaceParams
from bt_clutter.primitives.push import Push, PushParams
from bt_clutter.primitives.relocate import Relocate
from bt_clutter.primitives.remove import Remove
from bt_clutter.primitives.replace import Replace
from bt_clutter.sim.shelf_scenes import generate_shelf_scene

EYE = np.array(CAMERA_EYE)
YS = np.round(np.arange(-SHELF.half_width, SHELF.half_width + 1e-9, 0.025), 4)
EDGE = np.abs(YS) > SHELF.half_width - 0.08  # the housing meets the side walls there
REACH = FrontReach(
    YS, np.where(EDGE, np.nan, 0.58), np.where(EDGE, np.nan, 0.56),
    np.where(EDGE, np.nan, 0.70), np.where(EDGE, np.nan, 0.68),
    tray_depths=np.array([0.05, 0.07, 0.09]),
    tray_reached=np.array([[[False] * 3, [True, True, False]], [[True] * 3, [True] * 3]]),
    # The angled hands (sim/shelf_reach.py): their slanted lines reach the second row.
    angled_ys=np.round(np.r_[-np.arange(0.35, 0.149, -0.0125), np.arange(0.15, 0.351, 0.0125)], 4),
    angled_grasp_x=np.full(34, 0.74))


def truth_belief(n: int, depth: int, seed: int, target_seen: bool = False) -> ShelfBelief:
    """The generated scene's objects as perceived boxes, and the voxels the camera sees
    free past them (the target hidden: not in the belief, but it hides what is behind)."""
    scene = generate_shelf_scene(n_objects=n, target_depth=depth, seed=seed)
    boxes = []
    for k, o in enumerate(scene.objects):
        hx, hy = o.half_extents_xy()
        lo = np.array([o.x - hx, o.y - hy, SHELF.support_z])
        hi = np.array([o.x + hx, o.y + hy, SHELF.support_z + o.height])
        boxes.append((k == scene.target_index, lo, hi))
    objects = [ObjectBox(i, lo, hi, lo, hi, np.array([0.2, 0.3, 0.8]), 100)
               for i, (_, lo, hi) in enumerate(b for b in boxes if not b[0])]
    lo = np.array([SHELF.front_x, SHELF.center_y - SHELF.half_width, SHELF.support_z])
    hi = np.array([SHELF.back_x, SHELF.center_y + SHELF.half_width, SHELF.support_z + 0.2])
    grid = VoxelGrid.from_bounds(lo, hi, 0.01)
    blo = np.array([b[1] for b in boxes])
    bhi = np.array([b[2] for b in boxes])
    occupied = grid.in_boxes(blo, bhi)
    free = ~segments_hit_boxes(EYE, grid.centers(), blo, bhi).any(axis=1) & ~occupied
    target = None
    if target_seen:  # where it was seen (the belief keeps it once seen)
        tlo, thi = next((b[1], b[2]) for b in boxes if b[0])
        target = ObjectBox(-1, tlo, thi, tlo, thi, np.array([0.85, 0.1, 0.1]), 100,
                           is_target=True)
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -SHELF.support_z]), SHELF.support_z, lo, hi,
                       EYE, objects, target, VoxelBelief(grid, free, occupied))


def primitive_plan(move, belief):
    """The primitive's own plan of a planned move (raises what it would refuse with)."""
    if move.kind == "pick":
        return Relocate().plan(belief, move.as_dict(), PickPlaceParams())
    if move.kind == "push":
        return Push().plan(belief, move.as_dict(), PushParams())
    if move.kind == REMOVE:
        return Remove().plan(belief, move.as_dict(), PickPlaceParams())
    assert move.kind == REPLACE
    return Replace().plan(belief, move.as_dict(), PickPlaceParams())


def disagreements(problem: SearchProblem, belief: ShelfBelief) -> tuple[list[str], int]:
    out, checked = [], 0
    movable = problem.movable_items()
    for d in range(len(problem.dest.obj)):
        if not movable[int(problem.dest.obj[d])] or not problem.dest.first_ok[d]:
            continue
        move = problem.move(d)
        checked += 1
        try:
            plan = primitive_plan(move, belief)
        except PrimitiveFailure as failure:
            out.append(f"{move.kind} of {move.object} ({move.approach}): refused: {failure}")
            continue
        if plan.approach != move.approach:
            out.append(f"{move.kind} of {move.object}: planned {move.approach}, "
                       f"primitive {plan.approach}")
        if move.kind == REMOVE and plan.slot != move.tray_slot:
            out.append(f"remove of {move.object}: slot {move.tray_slot} vs {plan.slot}")
        if move.kind in ("pick", REMOVE):
            # The shared model, asked afresh (no hand given), picks the planned hand.
            o = next(b for b in belief.objects if b.id == move.object)
            others = [b for b in belief.objects if b.id != o.id]
            path = move_path(move.kind, o.lo, o.hi, belief.support_z,
                             np.array([b.lo for b in others]).reshape(-1, 3),
                             np.array([b.hi for b in others]).reshape(-1, 3),
                             np.asarray(move.dest_lo), np.asarray(move.dest_hi),
                             tray_slot=None if move.kind != REMOVE else move.tray_slot,
                             reach=REACH)
            if not path.ok or path.approach != move.approach:
                out.append(f"{move.kind} of {move.object}: move_path says {path.approach} "
                           f"{path.reason} {path.detail}")
    return out, checked


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8])
def test_every_planned_move_is_one_the_primitive_makes(n):
    bad, checked, pitched, angled = [], 0, 0, 0
    for depth in (1, 2):
        for seed in range(3):
            belief = truth_belief(n, depth, seed)
            sizes = [tuple(float(v) for v in o.hi - o.lo) for o in belief.objects[:2]]
            for tray in ({"tray_slots": 2}, {"tray_slots": 1, "tray_items": (
                    TrayItem(1, sizes[0]),)}, {"tray_slots": 0, "tray_items": (
                    TrayItem(0, sizes[0]), TrayItem(1, sizes[1]))}):
                params = SearchParams.of(k_t=300, k_v=8, reach=REACH, **tray)
                problem = SearchProblem.build(belief, params, seed=seed)
                found, count = disagreements(problem, belief)
                bad += [f"n{n} d{depth} s{seed} {tray}: {b}" for b in found]
                checked += count
                pitched += sum(a == "front_pitched" for a in problem.dest.approach)
                angled += sum(a.startswith("front_angled") for a in problem.dest.approach)
    assert checked > 50
    assert angled == 0  # the angled hands take only the target (not a search object)
    assert bad == [], "\n".join(bad[:20])


def test_a_remove_to_the_near_tray_slot_takes_the_pitched_hand_only_where_it_is_clear():
    """The level hand cannot serve slot 0: with slot 1 taken, a remove goes pitched, and
    only for an object whose neighbours leave the pitched hand's housing room."""
    belief = truth_belief(8, 2, 1)
    size = tuple(float(v) for v in belief.objects[0].hi - belief.objects[0].lo)
    params = SearchParams.of(k_t=300, k_v=8, reach=REACH, tray_slots=1,
                             tray_items=(TrayItem(1, size),))
    problem = SearchProblem.build(belief, params, seed=0)
    removes = [d for d in range(len(problem.dest.obj)) if problem.dest.kind[d] == REMOVE]
    assert removes
    for d in removes:
        move = problem.move(d)
        assert (move.tray_slot, move.approach) == (0, "front_pitched")
    # An object whose pitched path meets a neighbour gets no remove at all.
    with_remove = {int(problem.dest.obj[d]) for d in removes}
    for i, o in enumerate(problem.objects):
        if i in with_remove or not problem.graspable[i]:
            continue
        others = [b for b in belief.objects if b.id != o.id]
        path = move_path(REMOVE, o.lo, o.hi, belief.support_z,
                         np.array([b.lo for b in others]), np.array([b.hi for b in others]),
                         tray_occupied=(1,), reach=REACH)
        assert not path.ok or problem._refused(i, REMOVE).size or not len(
            problem.dest.of_object[i])
    assert TRAY.slots == 2


@pytest.mark.parametrize("target_seen", [False, True])
def test_the_last_resort_never_hides_or_blocks_a_seen_object_or_the_target(target_seen):
    """The last resort's places (thesis_rules: the spacing preferences dropped) over the
    generated scenes: never in front of a seen object's face or the target's, never in a
    grasp path, never nearer another box than min_object_clearance."""
    checked = 0
    for n in (5, 7, 8):
        for depth in (1, 2):
            for seed in range(3):
                belief = truth_belief(n, depth, seed, target_seen)
                params = thesis_rules(SearchParams.of(k_t=300, k_v=20, reach=REACH))
                c = params.placement.min_object_clearance
                assert c == pytest.approx(0.03)
                problem = SearchProblem.build(belief, params, seed=seed)
                faces = [problem._face(o) for o in belief.perceived]
                # Grasp paths: each object's with the hand it is moved with (push-only
                # objects have none), the target's with the level hand.
                paths = [*problem.access_rects[: len(problem.objects)], *(
                    [grasp_rects(FRONT_HAND, SHELF.front_x, grasp_x(belief.target, FRONT_HAND),
                                 float(belief.target.center[1]), belief.target.width)]
                    if belief.target is not None else [])]
                ids = [o.id for o in belief.perceived]
                for d in range(len(problem.dest.obj)):
                    if problem.dest.kind[d] != "pick":
                        continue
                    checked += 1
                    own = problem.objects[int(problem.dest.obj[d])].id
                    lo, hi = problem.dest.lo[d:d + 1], problem.dest.hi[d:d + 1]
                    rect = box_rects(lo, hi)
                    for j, o in enumerate(belief.perceived):
                        if ids[j] == own:
                            continue
                        walled = problem.access_blockers[j] & int(1 << 62) if j < len(
                            problem.objects) else 0
                        if not walled:  # (beyond the hand's reach anyway: may be walled in)
                            assert not segments_hit_boxes(EYE, faces[j], lo, hi).any()
                            assert not len(paths[j]) or not rects_overlap(rect, paths[j]).any()
                        grown = rect + np.array([[-c, -c, c, c]]) * 0.999
                        assert not rects_overlap(grown, box_rects(o.lo, o.hi)).any()
    assert checked > 100
