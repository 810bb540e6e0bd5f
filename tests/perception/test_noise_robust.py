"""Tabletop perception rules for a camera with depth noise (pure numpy: no simulator)."""

from __future__ import annotations

import numpy as np

from bt_clutter.domain.duplo import COLORS
from bt_clutter.perception.bricks import measure_brick, top_height
from bt_clutter.perception.table import plane_noise
from bt_clutter.perception.tabletop import table_colored

PLANE = np.array([0.0, 0.0, 1.0, 0.0])  # z = 0
TABLE_RGB = np.array([0.80, 0.72, 0.58])


def test_plane_noise_is_measured_below_the_plane_whatever_stands_on_it():
    rng = np.random.default_rng(0)
    table = np.column_stack([rng.random((4000, 2)), rng.normal(0.0, 0.002, 4000)])
    objects = np.column_stack([rng.random((3000, 2)), rng.uniform(0.004, 0.04, 3000)])
    sigma = plane_noise(np.vstack([table, objects]), PLANE)
    assert abs(sigma - 0.002) < 0.0002
    flat = table.copy()
    flat[:, 2] = 0.0
    assert plane_noise(flat, PLANE) == 0.0


def test_table_coloured_points_are_told_from_every_brick_colour():
    rng = np.random.default_rng(1)
    shade = rng.uniform(0.5, 1.0, (50, 1))
    table = np.clip(TABLE_RGB * shade, 0, 1)
    bricks = np.vstack([np.array(c) * shade for c in COLORS.values()])
    inliers = np.clip(TABLE_RGB * rng.uniform(0.6, 1.0, (200, 1)), 0, 1)
    assert table_colored(table, inliers).all()
    assert not table_colored(bricks, inliers).any()
    assert not table_colored(bricks, np.zeros((0, 3))).any()


def test_a_noisy_top_is_the_face_not_the_highest_point():
    rng = np.random.default_rng(2)
    top = 0.0192
    face = top + rng.normal(0.0, 0.0018, 150)
    sides = rng.uniform(0.006, top, 60)
    z = np.concatenate([face, sides])
    assert z.max() - top > 0.003  # the highest noisy point is millimetres too high
    assert abs(top_height(z, noise=0.0018) - top) < 0.0008
    assert top_height(z, noise=0.0) == z.max()  # perfect depth: the maximum, as before
    pts = np.column_stack([rng.uniform(0, 0.03, len(z)), rng.uniform(0, 0.03, len(z)), z])
    colors = np.tile(COLORS["red"], (len(z), 1))
    assert abs(measure_brick(pts, colors, 0.0, noise=0.0018).top_z - top) < 0.0008
