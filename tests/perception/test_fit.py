"""Fitting one known footprint around points, clear of forbidding evidence (perception.fit)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic import face_points

from bt_clutter.perception.fit import fit_rect

L4, W = 0.0636, 0.0318


def test_a_half_seen_2x4_extends_away_from_the_seen_table():
    # The left half of a 2x4 lying along x at (0.5, 0): its right half is hidden.
    half = face_points("2x2", 0.5 - W / 2, 0.0, 0.0)[:, :2]
    table_left = np.c_[np.full(12, 0.5 - W - 0.01), np.linspace(-0.012, 0.012, 12)]
    fit = fit_rect(half, L4, W, table_left, [0.0])
    assert fit is not None and fit.forbidden == 0
    # As far from the seen table as the points allow (within the points' sampling).
    assert fit.center == pytest.approx([0.5, 0.0], abs=0.004)
    assert fit.yaw == pytest.approx(0.0)
    # Seen table on both sides along x: the 2x4 can only lie across, along y ...
    table_right = table_left + [W + 0.02, 0.0]  # 1 cm right of the seen half
    across = fit_rect(half, L4, W, np.r_[table_left, table_right], [0.0])
    assert across is not None and abs(across.yaw) == pytest.approx(math.pi / 2)
    # ... and with the table seen all around, nowhere.
    along = np.linspace(0.47, 0.50, 12)
    table_ring = np.r_[table_left, table_right, np.c_[along, np.full(12, W / 2 + 0.01)],
                       np.c_[along, np.full(12, -W / 2 - 0.01)]]
    assert fit_rect(half, L4, W, table_ring, [0.0]) is None


def test_the_long_side_may_lie_across_the_given_angle():
    brick = face_points("2x4", 0.5, 0.0, math.pi / 2)[:, :2]
    fit = fit_rect(brick, L4, W, np.zeros((0, 2)), [0.0])
    assert fit is not None
    assert abs(fit.yaw) == pytest.approx(math.pi / 2)
    assert fit.center == pytest.approx([0.5, 0.0], abs=0.002)


def test_points_no_footprint_holds_and_stray_points():
    two_apart = np.r_[face_points("2x2", 0.5, 0.0, 0.0)[:, :2],
                      face_points("2x2", 0.6, 0.0, 0.0)[:, :2]]
    assert fit_rect(two_apart, L4, W, np.zeros((0, 2)), [0.0]) is None
    one = face_points("2x2", 0.5, 0.0, 0.0)[:, :2]
    stray = np.r_[one, [[0.5 + W / 2 + 0.006, 0.0]]]
    assert fit_rect(stray, W, W, np.zeros((0, 2)), [0.0]) is None
    fit = fit_rect(stray, W, W, np.zeros((0, 2)), [0.0], outliers=1)
    assert fit is not None
    assert fit.center == pytest.approx([0.5, 0.0], abs=0.002)
