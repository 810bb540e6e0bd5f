"""Grasp feasibility on hand-made clouds: which bricks the Panda's fingers can take."""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic import face_points, make_belief, make_brick

from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_WIDTH
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.geometry.grasp import (
    Grasp,
    brick_grasps,
    check_grasp,
    finger_volume_mask,
    pickable_bricks,
)

L4 = 0.0636
W = BRICK_WIDTH


def test_lone_brick_is_pickable_at_every_grasp_yaw_of_a_2x2():
    belief = make_belief([make_brick(0, "2x2", 0.5, 0.0, 0.3)])
    verdicts = brick_grasps(belief, belief.bricks[0], PANDA_HAND)
    assert verdicts and all(v.feasible for v in verdicts)
    assert {round(v.grasp.yaw, 3) for v in verdicts} == {0.3, round(0.3 + math.pi / 2, 3)}
    best = pickable_bricks(belief, PANDA_HAND)[0]
    assert best.opening == pytest.approx(0.048)
    assert best.tip_z == pytest.approx(0.004)
    assert np.allclose(best.xy, [0.5, 0.0], atol=1e-3)


def test_long_sides_touching_block_both_grasps():
    # Two 2x4 side by side, 1 mm apart: the fingers close across the short side,
    # right where the neighbour lies.
    a = make_brick(0, "2x4", 0.5, 0.0)
    b = make_brick(1, "2x4", 0.5, W + 0.001, color="blue")
    belief = make_belief([a, b])
    assert pickable_bricks(belief, PANDA_HAND) == {}
    reasons = {v.reason for v in brick_grasps(belief, a, PANDA_HAND)}
    assert reasons == {"fingers blocked"}


def test_end_to_end_bricks_are_cluttered_but_pickable():
    # The thesis would spread this region; the pads touch the middle of each
    # brick's long sides, far from the other brick's end.
    a = make_brick(0, "2x4", 0.5, 0.0)
    b = make_brick(1, "2x4", 0.5 + L4 + 0.001, 0.0, color="blue")
    grasps = pickable_bricks(make_belief([a, b]), PANDA_HAND)
    assert set(grasps) == {0, 1}
    assert all(g.opening == pytest.approx(0.048) for g in grasps.values())


def test_a_2x2_with_a_near_neighbour_is_taken_across_the_other_axis():
    a = make_brick(0, "2x2", 0.5, 0.0)
    b = make_brick(1, "2x2", 0.5, W + 0.012, color="green")  # 12 mm gap along +y
    belief = make_belief([a, b])
    verdicts = brick_grasps(belief, a, PANDA_HAND)
    by_yaw = {round(v.grasp.yaw, 3): v.feasible for v in verdicts if v.grasp.opening == 0.048}
    assert by_yaw == {0.0: False, round(math.pi / 2, 3): True}
    assert pickable_bricks(belief, PANDA_HAND)[0].yaw == pytest.approx(math.pi / 2)


def test_narrower_opening_fits_a_gap_the_wide_one_does_not():
    # 2x4 neighbours along the closing axis, 19 mm away: their nearest points lie
    # 36.3 mm from the centre (1.4 mm inside the edge); the fingers' outer faces reach
    # 21 + 14.3 + 2 mm (margin) at a 42 mm opening, 19 + 14.3 + 2 mm at 38 mm.
    a = make_brick(0, "2x4", 0.5, 0.0)
    gap = 0.019
    b = make_brick(1, "2x4", 0.5, W + gap, color="blue")
    c = make_brick(2, "2x4", 0.5, -(W + gap), color="green")
    g = pickable_bricks(make_belief([a, b, c]), PANDA_HAND)[0]
    assert g.opening == pytest.approx(0.038)
    assert g.clearance == pytest.approx(0.0363 - 0.019 - PANDA_HAND.pad_depth, abs=3e-4)


def test_points_below_the_fingertips_do_not_block():
    # The top brick of a two-layer pile: the fingers stop above the layer below,
    # whose top face sticks out beside it.
    top = make_brick(0, "2x2", 0.5, 0.0, level=1)
    below = make_brick(1, "2x4", 0.5, 0.0, yaw=math.pi / 2, color="blue")
    belief = make_belief([top, below])
    grasps = pickable_bricks(belief, PANDA_HAND)
    assert 0 in grasps
    assert grasps[0].tip_z == pytest.approx(BRICK_HEIGHT + 0.004)
    # The bottom brick has another brick on it.
    assert {v.reason for v in brick_grasps(belief, below, PANDA_HAND)} == {"covered"}


def test_one_point_high_in_the_approach_column_blocks():
    g = Grasp(0, np.array([0.5, 0.0]), 0.0, 0.004, 0.048)
    finger_y = 0.024 + PANDA_HAND.pad_depth / 2  # middle of the +y finger
    high = np.array([[0.5, finger_y, 0.10]])
    assert finger_volume_mask(high, g, PANDA_HAND, inner_half=W / 2).all()
    assert not check_grasp(high, g, PANDA_HAND).feasible
    # Beside the pad (along the brick), the same height is free.
    beside = np.array([[0.5 + PANDA_HAND.pad_width / 2 + 0.005, finger_y, 0.10]])
    assert check_grasp(beside, g, PANDA_HAND).feasible


def test_merged_same_colour_bricks_are_not_pickable():
    pts = np.concatenate([face_points("2x4", 0.5, 0.0, 0.0), face_points("2x4", 0.5, W, 0.0)])
    merged = make_brick(0, "2x4", 0.5, W / 2, points=pts)
    merged.extent[:2] = [L4, 2 * W]
    verdicts = brick_grasps(make_belief([merged]), merged, PANDA_HAND)
    assert {v.reason for v in verdicts} == {"merged bricks"}


def test_opening_narrower_than_the_brick_is_refused():
    g = Grasp(0, np.array([0.5, 0.0]), 0.0, 0.004, W + 0.001)
    assert check_grasp(np.zeros((0, 3)), g, PANDA_HAND).reason == "brick too wide"
    wide = Grasp(0, np.array([0.5, 0.0]), 0.0, 0.004, PANDA_HAND.max_opening + 0.01)
    assert check_grasp(np.zeros((0, 3)), wide, PANDA_HAND).reason == "brick too wide"


def test_fragments_of_no_brick_are_obstacles():
    a = make_brick(0, "2x4", 0.5, 0.0)
    fragment = face_points("2x2", 0.5, W / 2 + 0.005 + 0.0159, 0.0)  # 5 mm beside a's long side
    assert pickable_bricks(make_belief([a], extra=fragment), PANDA_HAND) == {}
    assert 0 in pickable_bricks(make_belief([a]), PANDA_HAND)


def test_a_2x4_is_taken_by_one_half_so_two_2x2_end_to_end_give_one_brick():
    lone = make_brick(0, "2x4", 0.5, 0.0)
    g = pickable_bricks(make_belief([lone]), PANDA_HAND)[0]
    assert abs(g.offset) == pytest.approx(0.0159)
    assert abs(g.xy[0] - 0.5) == pytest.approx(0.0159, abs=1e-3)
    # An end the camera does not see (only half the top face visible) is not offered.
    half = make_brick(0, "2x4", 0.5, 0.0, points=face_points("2x2", 0.5159, 0.0, 0.0))
    offsets = {round(v.grasp.offset, 4) for v in brick_grasps(make_belief([half]), half,
                                                              PANDA_HAND)}
    assert offsets == {0.0, 0.0159}
