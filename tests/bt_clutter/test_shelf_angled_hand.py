"""The angled front hands (the pitched hand turned towards the nearer side wall) in the one
reach model: the reach table along slanted lines, the slanted footprints, the remove's
hand choice shared by the planner (clearance problem, move_path) and the remove primitive.

A target in an outer column's second row (x 0.73, |y| 0.275, the shelf experiment's
"target out of reach" episodes): straight in, both hands' housings meet the side wall;
angled, the planner clears its path and the primitive takes it with the same hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief, VoxelBelief, VoxelGrid
from bt_clutter.domain.shelf import (
    ANGLED_LEFT_HAND,
    ANGLED_RIGHT_HAND,
    CAMERA_EYE,
    PITCHED_HAND,
    SHELF,
    TARGET,
    angled_width,
)
from bt_clutter.geometry.shelf import (
    ANGLED_LINE_X,
    FrontReach,
    box_rects,
    grasp_rects,
    rects_overlap,
    segments_hit_boxes,
    wall_rects,
)
from bt_clutter.geometry.shelf_moves import REMOVE, interior_bounds, move_path, pick_rects
from bt_clutter.planners.shelf import SearchParams
from bt_clutter.planners.shelf.clearance import OUT_OF_REACH, clearance_problem, plan_clearance
from bt_clutter.primitive import PrimitiveFailure
from bt_clutter.primitives._pick_place import PickPlaceParams
from bt_clutter.primitives.remove import Remove

EYE = np.array(CAMERA_EYE)
YS = np.round(np.arange(-SHELF.half_width, SHELF.half_width + 1e-9, 0.025), 4)
EDGE = np.abs(YS) > 0.24  # straight in, the housing meets the side walls beyond the first row
ANGLED_YS = np.round(np.r_[-np.arange(0.35, 0.149, -0.0125), np.arange(0.15, 0.351, 0.0125)], 4)
# Shaped like the Panda's (sim/shelf_reach.py): the angled lines reach x 0.74 up to
# |y| 0.2875 at ANGLED_LINE_X, less towards the walls.
REACH = FrontReach(
    YS, np.where(EDGE, 0.50, 0.58), np.where(EDGE, 0.50, 0.56),
    np.where(EDGE, 0.50, 0.74), np.where(EDGE, 0.50, 0.68),
    tray_depths=np.array([0.05, 0.07, 0.09]),
    tray_reached=np.array([[[False] * 3, [True] * 3], [[True] * 3, [True] * 3]]),
    angled_ys=ANGLED_YS,
    angled_grasp_x=np.where(np.abs(ANGLED_YS) <= 0.2875, 0.74, 0.69))


def box(x: float, y: float, dx: float = 0.04, dy: float = 0.04, h: float = 0.10):
    lo = np.array([x - dx / 2, y - dy / 2, SHELF.support_z])
    return lo, lo + np.array([dx, dy, h])


def belief_of(boxes, target) -> ShelfBelief:
    """The boxes perceived, the target seen (as the belief keeps it once seen), and the
    voxels the camera sees free past them."""
    objects = [ObjectBox(i, lo, hi, lo, hi, np.array([0.2, 0.3, 0.8]), 100)
               for i, (lo, hi) in enumerate(boxes)]
    tlo, thi = target
    seen = ObjectBox(-1, tlo, thi, tlo, thi, np.array([0.85, 0.1, 0.1]), 100, is_target=True)
    lo = np.array([SHELF.front_x, SHELF.center_y - SHELF.half_width, SHELF.support_z])
    hi = np.array([SHELF.back_x, SHELF.center_y + SHELF.half_width, SHELF.support_z + 0.2])
    grid = VoxelGrid.from_bounds(lo, hi, 0.01)
    blo = np.array([b[0] for b in [*boxes, target]])
    bhi = np.array([b[1] for b in [*boxes, target]])
    occupied = grid.in_boxes(blo, bhi)
    free = ~segments_hit_boxes(EYE, grid.centers(), blo, bhi).any(axis=1) & ~occupied
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -SHELF.support_z]), SHELF.support_z, lo, hi,
                       EYE, objects, seen, VoxelBelief(grid, free, occupied))


def test_the_angled_reach_is_looked_up_along_the_hands_slanted_line():
    left, right = ANGLED_LEFT_HAND.approach, ANGLED_RIGHT_HAND.approach
    assert REACH.reachable("grasp", 0.73, 0.275, left)[0]
    assert REACH.reachable("grasp", 0.73, -0.275, right)[0]
    assert not REACH.reachable("grasp", 0.73, 0.275, right)[0]  # each hand its own side
    assert not REACH.reachable("grasp", 0.73, 0.275, PITCHED_HAND.approach)[0]
    assert not REACH.reachable("push", 0.73, 0.275, left)[0]  # grasps only
    # Nearer the front on the same line: that line's offset at ANGLED_LINE_X decides.
    slope = np.tan(np.radians(ANGLED_LEFT_HAND.heading_deg))
    y_line = 0.33 - slope * (ANGLED_LINE_X - 0.70)  # the line through (0.73, 0.33 - ...)
    assert not REACH.reachable("grasp", 0.74, 0.33, left)[0]
    assert REACH.reachable("grasp", 0.70, y_line, left)[0] == (abs(0.33) <= 0.2875)
    assert not FrontReach(YS, *[np.full(len(YS), 0.7)] * 4).reachable("grasp", 0.6, 0.2, left)[0]


def test_the_angled_footprints_follow_the_slanted_line_and_stay_inside_the_shelf():
    lo, hi = box(0.73, 0.275)
    rects = pick_rects(ANGLED_LEFT_HAND, lo, hi)
    assert not rects_overlap(rects, wall_rects(SHELF)).any()  # the walls: the reach model's
    straight = pick_rects(PITCHED_HAND, lo, hi)
    assert rects_overlap(straight, wall_rects(SHELF)).any()
    # The hand comes from the middle: a box straight in front of the target, by the wall,
    # is off its path (its arm comes down to y ~0.30 there: ArmBand), one on the line
    # towards the middle is on it.
    in_front, on_line = box(0.50, 0.335, 0.05, 0.03), box(0.56, 0.16)
    assert not rects_overlap(rects, box_rects(*[np.array([b]) for b in in_front])).any()
    assert rects_overlap(rects, box_rects(*[np.array([b]) for b in on_line])).any()
    assert rects_overlap(straight, box_rects(*[np.array([b]) for b in in_front])).any()
    # The fingers open around the turned box's extent across them.
    assert angled_width(0.04, 0.04, 33.0) == pytest.approx(0.04 * (np.cos(0.576) + np.sin(0.576)),
                                                           abs=1e-3)
    narrow = grasp_rects(ANGLED_LEFT_HAND, SHELF.front_x, 0.73, 0.275, 0.04,
                         inside=interior_bounds())
    assert len(narrow) and (narrow[:, 3] <= SHELF.half_width + 1e-9).all()


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_planner_and_remove_primitive_take_the_outer_second_row_target_with_the_angled_hand(side):
    hand = ANGLED_LEFT_HAND if side > 0 else ANGLED_RIGHT_HAND
    target = box(0.73, side * 0.275)
    blocker = box(0.56, side * 0.16)  # on the angled hand's line, not in front of the target
    aside = box(0.53, -side * 0.20, 0.06, 0.05, 0.17)
    belief = belief_of([blocker, aside], target)
    params = SearchParams.of(k_v=20, reach=REACH)
    problem = clearance_problem(belief, params, np.random.default_rng(0))
    t = len(problem.objects) - 1
    assert problem.hands[t] is hand
    assert problem.access_blockers[t] == 1 << 0  # the blocker only, no wall
    plan = plan_clearance(belief, params, np.random.default_rng(0))
    assert plan.reason != OUT_OF_REACH and len(plan.moves) == 1
    assert plan.moves[0].object == 0  # clear the blocker first
    # Cleared: the shared model and the primitive pick the angled hand for the target.
    cleared = belief_of([aside], target)
    path = move_path(REMOVE, *target, SHELF.support_z, np.array([aside[0]]),
                     np.array([aside[1]]), tray_occupied=(), reach=REACH)
    assert path.ok and path.hand is hand
    remove = Remove().plan(cleared, {"object": "target"}, PickPlaceParams())
    assert remove.approach == hand.approach
    assert plan_clearance(cleared, params, np.random.default_rng(0)).moves == ()
    # With the blocker there, the primitive refuses (the planner's same footprints).
    with pytest.raises(PrimitiveFailure, match="collision"):
        Remove().plan(belief, {"object": "target"}, PickPlaceParams())


def test_a_turned_target_is_taken_angled_a_wide_object_never():
    """The target's perceived box, axis-aligned, is 5.6 cm square when it stands turned 45
    deg; across the turned fingers it is at most its known footprint's diagonal (5.7 cm),
    so it fits. Another object as wide across them (8 cm) does not."""
    target = box(0.73, 0.27, 0.056, 0.056)
    problem = clearance_problem(belief_of([], target), SearchParams.of(k_v=20, reach=REACH),
                                np.random.default_rng(0))
    t = len(problem.objects) - 1
    assert problem.hands[t] is ANGLED_LEFT_HAND and problem.access_blockers[t] == 0
    wide = box(0.73, 0.27, 0.056, 0.056)
    path = move_path(REMOVE, *wide, SHELF.support_z, np.zeros((0, 3)), np.zeros((0, 3)),
                     reach=REACH)
    assert not path.ok
    capped = move_path(REMOVE, *wide, SHELF.support_z, np.zeros((0, 3)), np.zeros((0, 3)),
                       reach=REACH, across_cap=TARGET.diagonal)
    assert capped.ok and capped.hand is ANGLED_LEFT_HAND
