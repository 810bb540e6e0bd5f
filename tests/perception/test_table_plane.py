"""Pass-through and RANSAC table plane: the table is found and removed, objects remain."""

from __future__ import annotations

import numpy as np

from bt_clutter.perception.table import fit_table_plane, height_above, passthrough, plane_z_at


def _table_with_box(seed: int = 0):
    rng = np.random.default_rng(seed)
    table = np.column_stack(
        [rng.uniform(0.3, 0.8, 5000), rng.uniform(-0.3, 0.3, 5000), np.full(5000, 0.01)]
    )
    box = rng.uniform([0.5, 0.0, 0.015], [0.53, 0.03, 0.03], (300, 3))
    floor = np.column_stack(
        [rng.uniform(-1, 2, 2000), rng.uniform(-1, 1, 2000), np.full(2000, -0.7)]
    )
    return np.vstack([table, box, floor]), len(table), len(box)


def test_passthrough_cuts_the_floor():
    points, n_table, n_box = _table_with_box()
    keep = passthrough(points, (0.25, -0.4, -0.05), (0.85, 0.4, 0.3))
    assert keep[: n_table + n_box].all()
    assert keep[n_table + n_box :].sum() < 200  # floor points under the table box are outside z too


def test_plane_is_the_table_and_objects_stay_above():
    points, n_table, n_box = _table_with_box()
    points = points[: n_table + n_box]
    plane, inliers = fit_table_plane(points, rng=3)
    assert plane[2] > 0.999
    assert abs(plane_z_at(plane, 0.5, 0.0) - 0.01) < 1e-6
    assert inliers[:n_table].all() and not inliers[n_table:].any()
    above = height_above(points, plane) > 0.004
    assert above.sum() == n_box


def test_plane_fit_is_deterministic_for_a_seed():
    points, *_ = _table_with_box(seed=1)
    points = points + np.random.default_rng(2).normal(0, 0.001, points.shape)
    a, ia = fit_table_plane(points, rng=7)
    b, ib = fit_table_plane(points, rng=7)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ia, ib)


def test_passthrough_with_a_two_dimensional_box_cuts_in_top_view():
    pts = np.array([[0.0, 0.0, 5.0], [1.0, 1.0, -3.0], [1.0001, 0.5, 0.0], [0.5, -0.1, 0.0]])
    keep = passthrough(pts, np.array([0.0, 0.0]), np.array([1.0, 1.0]))
    assert keep.tolist() == [True, True, False, False]  # heights play no part
