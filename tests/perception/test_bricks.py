"""Brick measurement (yaw, extent, size, colour) and colour-aware clustering, without a simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bt_clutter.domain.duplo import BRICK_SIZES, COLORS
from bt_clutter.perception.bricks import (
    FILL_RADIUS,
    SIZE_FILL,
    TOP_BAND,
    color_clusters,
    footprint_fill,
    measure_brick,
    neighbour_counts,
    principal_yaw,
    size_known,
)


def _top_face(size: str, x: float, y: float, yaw: float, step: float = 0.003) -> np.ndarray:
    length, width, height = BRICK_SIZES[size]
    a = np.arange(-length / 2, length / 2 + 1e-9, step)
    b = np.arange(-width / 2, width / 2 + 1e-9, step)
    aa, bb = np.meshgrid(a, b)
    c, s = math.cos(yaw), math.sin(yaw)
    xs = x + c * aa - s * bb
    ys = y + s * aa + c * bb
    return np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, height)])


def _angle_err(a: float, b: float, period: float = math.pi) -> float:
    d = (a - b) % period
    return math.degrees(min(d, period - d))


@pytest.mark.parametrize("yaw_deg", [-80, -35, 0, 20, 60, 89])
def test_2x4_yaw_from_principal_axis(yaw_deg):
    yaw = math.radians(yaw_deg)
    pts = _top_face("2x4", 0.5, 0.0, yaw)
    assert _angle_err(principal_yaw(pts[:, :2]), yaw) < 2
    m = measure_brick(pts, np.tile(COLORS["red"], (len(pts), 1)), table_z=0.0)
    assert m.size == "2x4" and m.color == "red"
    assert -math.pi / 2 < m.yaw <= math.pi / 2
    np.testing.assert_allclose(m.centroid[:2], [0.5, 0.0], atol=0.002)


@pytest.mark.parametrize("yaw_deg", [10, 30, 44])
def test_2x2_yaw_from_min_area_rectangle(yaw_deg):
    yaw = math.radians(yaw_deg)
    pts = _top_face("2x2", 0.4, 0.1, yaw)
    m = measure_brick(pts, np.tile(COLORS["yellow"], (len(pts), 1)), table_z=0.0)
    assert m.size == "2x2" and m.color == "yellow"
    assert _angle_err(m.yaw, yaw, period=math.pi / 2) < 3  # a square's yaw is defined mod 90
    assert abs(m.extent[2] - 0.0192) < 1e-9


def test_touching_colours_split_same_colour_merges():
    a = _top_face("2x2", 0.5, 0.0, 0.0)
    b = _top_face("2x2", 0.5, 0.0318, 0.0)  # touching along y
    red, green = COLORS["red"], COLORS["green"]
    pts = np.vstack([a, b])
    shade = np.linspace(0.6, 1.0, len(pts))[:, None]  # shading must not split a brick
    two = np.vstack([np.tile(red, (len(a), 1)), np.tile(green, (len(b), 1))]) * shade
    labels = color_clusters(pts, two)
    assert len(set(labels[: len(a)])) == 1 and len(set(labels[len(a) :])) == 1
    assert labels[0] != labels[-1]
    one = np.tile(red, (len(pts), 1)) * shade
    assert len(set(color_clusters(pts, one).tolist())) == 1


def test_neighbour_counts_by_gap():
    a = _top_face("2x2", 0.5, 0.0, 0.0)
    b = _top_face("2x2", 0.5, 0.0318 + 0.005, 0.0)  # 5 mm apart: neighbours
    c = _top_face("2x2", 0.5, 0.2, 0.0)  # far
    np.testing.assert_array_equal(neighbour_counts([a, b, c], gap=0.01), [1, 1, 0])
    np.testing.assert_array_equal(neighbour_counts([a, b, c], gap=0.003), [0, 0, 0])


def test_side_face_fragment_joins_its_brick_not_a_neighbour():
    top = _top_face("2x2", 0.5, 0.0, 0.0)
    # A sparse row on the -X side face, 12 mm below the top edge: too far to link directly.
    side = np.column_stack(
        [np.full(9, 0.5 - 0.0159), np.linspace(-0.015, 0.015, 9), np.full(9, 0.0192 - 0.012)]
    )
    other = _top_face("2x2", 0.5 - 0.0318 - 0.001, 0.0, 0.0)  # a green brick touching that side
    pts = np.vstack([top, side, other])
    red, green = COLORS["red"], COLORS["green"]
    cols = np.vstack([np.tile(red, (len(top) + len(side), 1)), np.tile(green, (len(other), 1))])
    labels = color_clusters(pts, cols, z_scale=1.0)
    n = len(top)
    assert set(labels[: n + 9].tolist()) == {labels[0]}
    assert set(labels[n + 9 :].tolist()) == {labels[-1]} and labels[-1] != labels[0]


# ------------------------------------------------------------------ size evidence


def test_footprint_fill_of_a_whole_top_face_is_one():
    yaw = math.radians(30)
    pts = _top_face("2x4", 0.5, 0.1, yaw)
    fill = footprint_fill(pts, float(pts[:, 2].max()), np.array([0.5, 0.1]), yaw, 0.0636, 0.0318)
    assert fill == 1.0
    assert size_known(fill)


def test_half_hidden_2x4_fills_half_its_footprint_and_a_whole_2x2():
    """A 2x4 whose far half lies under another brick shows one 2x2's worth of top face:
    the 2x2 it is taken for looks whole; the 2x4 it is shows half."""
    length, width, _ = BRICK_SIZES["2x4"]
    pts = _top_face("2x4", 0.5, 0.0, 0.0)
    near = pts[pts[:, 0] <= 0.5]  # the half at x <= 0.5 seen
    top = float(pts[:, 2].max())
    as_2x4 = footprint_fill(near, top, np.array([0.5, 0.0]), 0.0, length, width)
    as_2x2 = footprint_fill(near, top, np.array([0.5 - width / 2, 0.0]), 0.0, width, width)
    assert 0.4 < as_2x4 < 0.6 and not size_known(as_2x4)
    assert as_2x2 == 1.0


def test_fill_counts_top_face_points_only():
    """Side-face points (a brick height below the top) show no top face."""
    pts = _top_face("2x2", 0.5, 0.0, 0.0)
    side = pts - np.array([0.0, 0.0, 0.015])
    fill = footprint_fill(side, float(pts[:, 2].max()), np.array([0.5, 0.0]), 0.0, 0.0318, 0.0318)
    assert fill == 0.0
    # ... unless the depth noise's band (3 sigma) reaches them.
    assert footprint_fill(side, float(pts[:, 2].max()), np.array([0.5, 0.0]), 0.0, 0.0318,
                          0.0318, noise=0.006) == 1.0


def test_fill_radius_boundary():
    """A footprint sample counts as seen with a top point within FILL_RADIUS, not beyond."""
    top = np.array([[0.0, 0.0, 0.02]])
    inside = footprint_fill(top + [FILL_RADIUS * 0.99, 0, 0], 0.02, np.zeros(2), 0.0, 1e-4, 1e-4,
                            n=1)
    outside = footprint_fill(top + [FILL_RADIUS * 1.01, 0, 0], 0.02, np.zeros(2), 0.0, 1e-4,
                             1e-4, n=1)
    assert inside == 1.0 and outside == 0.0


def test_size_known_threshold_boundary():
    assert size_known(SIZE_FILL)
    assert not size_known(SIZE_FILL - 1e-9)
    assert size_known(0.0, threshold=0.0)  # 0 trusts every call
    assert footprint_fill(np.zeros((0, 3)), 0.02, np.zeros(2), 0.0, 0.03, 0.03) == 0.0


def test_top_band_boundary():
    """Top-face points lie within TOP_BAND of the brick's top (or 3 sigma of the noise)."""
    def fill(dz: float, noise: float = 0.0) -> float:
        return footprint_fill(np.array([[0.0, 0.0, 0.02 - dz]]), 0.02, np.zeros(2), 0.0,
                              1e-4, 1e-4, noise=noise, n=1)
    assert fill(TOP_BAND * 0.99) == 1.0 and fill(TOP_BAND * 1.01) == 0.0
    sigma = TOP_BAND  # 3 sigma = 3 TOP_BAND
    assert fill(3 * sigma * 0.99, sigma) == 1.0 and fill(3 * sigma * 1.01, sigma) == 0.0
