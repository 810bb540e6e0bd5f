"""Direction rules of spread and tumble (thesis Fig. 2.10) on hand-made clouds."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.primitives.directions import (
    extents_along,
    quadrant_masks,
    smaller_extent_direction,
    spread_directions,
    tumble_direction,
    unit,
)


def _grid(xmin, xmax, ymin, ymax, step=0.005, z=0.01):
    xs = np.arange(xmin, xmax + 1e-9, step)
    ys = np.arange(ymin, ymax + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys)
    return np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z)]


REGION = _grid(0.40, 0.60, -0.10, 0.10)


def test_brick_at_the_minus_y_edge_spreads_towards_minus_y():
    # B sits 1 cm inside the region's -Y boundary and in the middle along X... nearly:
    # slightly forward, so along X the +X boundary is the closer one.
    sx, sy = spread_directions(REGION, center=(0.52, -0.09))
    assert sy == -1
    assert sx == +1


def test_brick_near_the_robot_side_spreads_towards_minus_x():
    sx, sy = spread_directions(REGION, center=(0.42, 0.03))
    assert (sx, sy) == (-1, +1)


def test_extents_are_distances_to_the_cloud_boundary():
    neg, pos = extents_along(REGION, (0.45, 0.0), "x")
    assert neg == pytest.approx(0.05)
    assert pos == pytest.approx(0.15)
    neg, pos = extents_along(REGION, (0.45, 0.0), "y")
    assert neg == pytest.approx(0.10) and pos == pytest.approx(0.10)


def test_band_restricts_the_extent_to_points_around_the_object():
    # An L-shaped cloud: a long arm along +X only at y = 0.1.
    cloud = np.concatenate([_grid(0.40, 0.45, -0.02, 0.10), _grid(0.45, 0.70, 0.08, 0.10)])
    center = (0.43, 0.0)
    # Whole cloud: +X reaches 0.70 -> push -X ...
    assert smaller_extent_direction(cloud, center, "x") == -1
    # ... but around the object (|dy| < 2 cm) the cloud ends at 0.45 -> push +X.
    assert smaller_extent_direction(cloud, center, "x", band=0.02) == +1


def test_ties_go_away_from_the_cloud_mean_then_plus():
    cloud = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.0, 0.0]])
    # centre at 0.05: equal extents, mean 0.0667 is ahead -> go -x
    assert smaller_extent_direction(cloud, (0.05, 0.0), "x") == -1
    sym = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    assert smaller_extent_direction(sym, (0.05, 0.0), "x") == +1


def test_tumble_direction_is_the_smaller_extent_along_the_chosen_axis():
    pile = _grid(0.50, 0.56, -0.03, 0.05)
    p = (0.54, 0.00)
    assert tumble_direction(pile, p, "x") == +1  # 2 cm ahead, 4 cm behind
    assert tumble_direction(pile, p, "y") == -1  # 3 cm to -y, 5 cm to +y


def test_quadrants_partition_the_cloud():
    masks = quadrant_masks(REGION)
    total = np.sum([m.astype(int) for m in masks], axis=0)
    assert np.all(total == 1)
    lo_lo = REGION[masks[0]]
    assert np.all(lo_lo[:, 0] < 0.50) and np.all(lo_lo[:, 1] < 0.0)
    hi_hi = REGION[masks[3]]
    assert np.all(hi_hi[:, 0] >= 0.50) and np.all(hi_hi[:, 1] >= 0.0)


def test_unit_vectors_and_bad_axes():
    assert np.allclose(unit("x", -1), [-1, 0])
    assert np.allclose(unit("y", 1), [0, 1])
    with pytest.raises(ValueError):
        unit("z", 1)
    with pytest.raises(ValueError):
        extents_along(np.zeros((3,)), (0, 0), "x")


def test_keep_inside_turns_a_push_that_would_leave_the_work_area():
    from bt_clutter.primitives.directions import keep_inside

    lo, hi = (0.32, -0.23), (0.68, 0.23)
    assert keep_inside((0.66, 0.0), "x", +1, 0.05, lo, hi) == -1   # would reach 0.71
    assert keep_inside((0.50, 0.0), "x", +1, 0.05, lo, hi) == +1   # stays inside
    assert keep_inside((0.50, -0.21), "y", -1, 0.05, lo, hi) == +1
    # neither way is inside: keep the thesis' direction
    assert keep_inside((0.50, 0.0), "y", -1, 1.0, lo, hi) == -1


def test_keep_inside_counts_the_margin_and_the_radial_reach():
    from bt_clutter.primitives.directions import keep_inside

    lo, hi = (0.32, -0.23), (0.68, 0.23)
    # end point 0.65 inside the box, but what the push drives 0.05 ahead is not
    assert keep_inside((0.60, 0.0), "x", +1, 0.05, lo, hi) == +1
    assert keep_inside((0.60, 0.0), "x", +1, 0.05, lo, hi, margin=0.05) == -1
    # inside the box but beyond the disc about the robot base
    assert keep_inside((0.60, 0.20), "x", +1, 0.03, lo, hi, radius=0.66) == -1
    assert keep_inside((0.60, 0.20), "x", +1, 0.03, lo, hi, radius=0.70) == +1
    # neither way is allowed: the thesis' direction stays
    assert keep_inside((0.50, 0.0), "x", +1, 0.5, lo, hi, radius=0.66) == +1


def test_path_blocked_looks_only_ahead_and_within_the_corridor():
    import numpy as np

    from bt_clutter.primitives.directions import path_blocked

    pts = np.array([[0.60, 0.05, 0.01]])
    assert not path_blocked(pts, (0.50, 0.0), "x", +1, 0.12, 0.03)   # beside the corridor
    assert path_blocked(pts, (0.50, 0.0), "x", +1, 0.12, 0.06)
    assert not path_blocked(pts, (0.50, 0.0), "x", +1, 0.05, 0.06)   # beyond its end
    assert not path_blocked(pts, (0.50, 0.0), "x", -1, 0.12, 0.06)   # behind
    assert path_blocked(pts, (0.60, -0.05), "y", +1, 0.12, 0.01)
    assert not path_blocked(np.zeros((0, 3)), (0.5, 0.0), "x", +1, 1.0, 1.0)


def test_away_from_edge_turns_a_push_into_a_pile_that_reaches_the_edge():
    from bt_clutter.primitives.directions import away_from_edge

    lo, hi = (0.32, -0.23), (0.68, 0.23)
    pile = np.array([[0.29, 0.00, 0.01], [0.45, 0.05, 0.03], [0.55, -0.02, 0.01]])
    # the pile's near end is already beyond the area: a push towards the robot turns
    assert away_from_edge(pile, "x", -1, lo, hi, 0.05) == +1
    assert away_from_edge(pile, "x", +1, lo, hi, 0.05) == +1
    # well inside on both sides along y: the thesis' direction stands
    assert away_from_edge(pile, "y", -1, lo, hi, 0.05) == -1
    # crowded on both sides: nothing better to do, keep it
    wide = np.array([[0.30, 0.0, 0.01], [0.67, 0.0, 0.01]])
    assert away_from_edge(wide, "x", -1, lo, hi, 0.05) == -1
    assert away_from_edge(np.zeros((0, 3)), "x", -1, lo, hi, 0.05) == -1
