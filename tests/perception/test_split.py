"""Splitting same-coloured clusters into the fewest known footprints, on synthetic clouds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic import face_points, table_points

from bt_clutter.geometry.grasp import local_coords
from bt_clutter.perception.split import SplitParams, segment_region, split_cluster

W, L4 = 0.0318, 0.0636


def cloud(specs, hide=None):
    """Top and side faces of ``(size, x, y, yaw, level)`` bricks, the table around them;
    ``(x, y, yaw, top)``: points under a brick with that footprint and top are hidden."""
    pts = np.concatenate([face_points(sz, x, y, yaw, lv, side=True) for sz, x, y, yaw, lv in specs])
    if hide is not None:
        x, y, yaw, top = hide
        under = (np.abs(local_coords(pts, (x, y), yaw)) <= W / 2).all(1) & (pts[:, 2] < top - 0.001)
        pts = pts[~under]
    return pts, table_points([(sz, x, y, yaw) for sz, x, y, yaw, _ in specs])


def summary(pieces):
    return sorted((p.size, round(p.top_z, 3)) for p in pieces)


@pytest.mark.parametrize("size", ["2x2", "2x4"])
def test_one_brick_is_one_piece(size):
    pts, table = cloud([(size, 0.5, 0.0, 0.3, 0)])
    pieces = split_cluster(pts, table)
    assert summary(pieces) == [(size, 0.019)]
    assert pieces[0].yaw == pytest.approx(0.3, abs=math.radians(2))
    assert np.allclose(pieces[0].center, [0.5, 0.0], atol=0.002)
    assert len(pieces[0].members) == len(pts)


def test_a_2x4_and_a_2x2_end_to_end():
    pts, table = cloud([("2x4", 0.5, 0.0, 0.0, 0), ("2x2", 0.5 + 0.0482, 0.0, 0.0, 0)])
    pieces = split_cluster(pts, table)
    assert summary(pieces) == [("2x2", 0.019), ("2x4", 0.019)]
    centers = sorted(float(p.center[0]) for p in pieces)
    assert centers == pytest.approx([0.5, 0.5482], abs=0.003)


def test_two_2x4_side_by_side_turned():
    yaw = 0.2
    pts, table = cloud([("2x4", 0.5, 0.0, yaw, 0),
                        ("2x4", 0.5 - math.sin(yaw) * W, math.cos(yaw) * W + 0.0003, yaw, 0)])
    assert summary(split_cluster(pts, table)) == [("2x4", 0.019), ("2x4", 0.019)]


def test_a_2x2_on_a_2x4_of_the_same_colour():
    pts, table = cloud([("2x2", 0.5, 0.0, 0.3, 1), ("2x4", 0.49, 0.0, 0.0, 0)],
                       hide=(0.5, 0.0, 0.3, 0.0384))
    assert summary(split_cluster(pts, table)) == [("2x2", 0.038), ("2x4", 0.019)]


def test_a_brick_showing_a_sliver_under_another():
    pts, table = cloud([("2x2", 0.5, 0.0, 0.0, 1), ("2x2", 0.49, 0.008, 0.0, 0)],
                       hide=(0.5, 0.0, 0.0, 0.0384))
    assert summary(split_cluster(pts, table)) == [("2x2", 0.019), ("2x2", 0.038)]


def test_segment_region_splits_one_colour_and_leaves_a_lone_brick():
    a, table_a = cloud([("2x4", 0.5, 0.0, 0.0, 0), ("2x2", 0.5 + 0.0482, 0.0, 0.0, 0)])
    b, _ = cloud([("2x2", 0.5, 0.06, 0.0, 0)])
    pts = np.concatenate([a, b])
    components = np.r_[np.zeros(len(a), int), np.ones(len(b), int)]
    colors = np.zeros((len(pts), 3))
    cache: dict = {}
    seg = segment_region(pts, colors, components, ["red", "blue"], components, table_a,
                         cache=cache)
    assert sorted(np.unique(seg.labels).tolist()) == [0, 1, 2]
    assert sorted(p.size for p in seg.pieces.values()) == ["2x2", "2x4"]  # the split colour
    assert len({int(x) for x in seg.labels[len(a):]}) == 1  # the lone blue brick, one label
    # The same points again: the cached pieces, same labels.
    again = segment_region(pts + 1e-5, colors, components, ["red", "blue"], components, table_a,
                           cache=cache)
    assert np.array_equal(again.labels, seg.labels)


def other_colour(specs):
    """Points of bricks of another colour (context, not the cluster)."""
    return np.concatenate([face_points(sz, x, y, yaw, lv, side=True) for sz, x, y, yaw, lv in specs])


def test_a_2x4_seen_only_by_the_side_faces_of_its_two_ends_is_one_brick():
    # A blue 2x4 lies exactly on the red one, and something in front hides the middle
    # of the red side faces: the red brick shows two slivers of side face. Each
    # sliver alone is explained by a 2x2; the fewest footprints are one 2x4.
    red = face_points("2x4", 0.5, 0.0, 0.0, side=True)
    pts = red[(red[:, 2] < 0.019) & (np.abs(red[:, 0] - 0.5) > 0.012)]
    blue = face_points("2x4", 0.5, 0.0, 0.0, level=1, side=True)
    context = np.concatenate([blue, table_points([("2x4", 0.5, 0.0, 0.0)])])
    unmerged = split_cluster(pts, context, SplitParams(merge=False, exchange=False))
    assert sorted(p.size for p in unmerged) == ["2x2", "2x2"]
    pieces = split_cluster(pts, context)
    assert [p.size for p in pieces] == ["2x4"]
    assert np.allclose(pieces[0].center, [0.5, 0.0], atol=0.003)


def test_a_footprint_does_not_reach_over_another_colours_top_face():
    # A blue 2x2 lies against the red one's side at the same height: a red 2x4 over
    # both would put two bricks in one place.
    pts, table = cloud([("2x2", 0.5, 0.0, 0.0, 0)])
    beside = other_colour([("2x2", 0.5 + W + 0.0003, 0.0, 0.0, 0)])
    table = table[np.abs(table[:, 0] - (0.5 + W)) > W / 2 + 0.001]
    assert summary(split_cluster(pts, np.concatenate([beside, table]))) == [("2x2", 0.019)]


def test_separate_bricks_of_one_colour_each_get_their_own_orientation():
    # Once the first 2x4 is placed, the outline of the other two together shows none of
    # their edges: orientations taken from it alone split the second 2x4 in two 2x2s.
    specs = [("2x4", 0.40, 0.0, 2.5017, 0), ("2x4", 0.50, 0.06, 0.7246, 0),
             ("2x2", 0.58, -0.05, 0.1634, 0)]
    pts, table = cloud(specs)
    pieces = split_cluster(pts, table)
    assert summary(pieces) == [("2x2", 0.019), ("2x4", 0.019), ("2x4", 0.019)]
    for size, x, y, yaw, _ in specs:
        piece = min(pieces, key=lambda p: float(np.hypot(*(p.center - [x, y]))))
        assert piece.size == size
        turn = (piece.yaw - yaw) % (math.pi / 2 if size == "2x2" else math.pi)
        assert min(turn, (math.pi / 2 if size == "2x2" else math.pi) - turn) < math.radians(3)


def test_two_2x2s_touching_side_by_side_stay_two():
    # Nearly square-on, a blue brick against their ends: one cover weighed a 2x4 over
    # both and found two bricks; the merge must not undo that.
    red = [("2x2", 0.5, 0.0, 0.4153), ("2x2", 0.48490, 0.02864, 0.3831)]
    blue = [("2x2", 0.52946, 0.01299, 0.4104)]
    pts = np.concatenate([face_points(sz, x, y, a, side=True) for sz, x, y, a in red])
    context = np.concatenate([other_colour([(*b, 0) for b in blue]), table_points(red + blue)])
    assert sorted(p.size for p in split_cluster(pts, context)) == ["2x2", "2x2"]


def test_dilation_by_offsets_equals_scipy_binary_dilation():
    from scipy.ndimage import binary_dilation

    from bt_clutter.perception.split.raster import dilate as _dilate
    from bt_clutter.perception.split.raster import disk as _disk

    rng = np.random.default_rng(3)
    for radius in (1, 2, 3):
        yy, xx = np.mgrid[-radius:radius + 1, -radius:radius + 1]
        structure = (xx**2 + yy**2) <= radius**2
        for shape in ((1, 1), (5, 3), (40, 57)):
            grid = rng.random(shape) < 0.05
            grid[0, -1] = True  # a corner cell: the border is zero, nothing wraps
            assert np.array_equal(_dilate(grid, _disk(radius)),
                                  binary_dilation(grid, structure=structure))
