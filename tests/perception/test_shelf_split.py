"""Splitting same-coloured neighbours (perception.shelf_split), on synthetic point sets
sampled as the shelf camera samples upright objects: front faces every 2.5 mm, top
faces seen nearly edge-on in rows 2.5 cm apart in depth."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.perception.shelf import (
    downsample,
    merge_fragments,
    shelf_params,
    split_neighbours,
)
from bt_clutter.perception.shelf_split import (
    SplitParams,
    _face_begins,
    _slice_tops,
    split_labels,
    split_points,
)

STEP = 0.0025  # the camera's spacing across and up a front face
ROW = 0.025  # spacing of a top face's rows in depth
SUPPORT = 0.62


def front_face(x, y0, y1, z0, z1):
    ys, zs = np.meshgrid(np.arange(y0, y1 + 1e-9, STEP), np.arange(z0, z1 + 1e-9, STEP))
    return np.column_stack([np.full(ys.size, x), ys.ravel(), zs.ravel()])


def top_rows(x0, x1, y0, y1, z):
    xs = np.arange(x0 + ROW, x1 + 1e-9, ROW)
    ys = np.arange(y0, y1 + 1e-9, STEP)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])


def upright(x, y, depth, width, height, visible_from=0.0, top=True):
    """Points of an upright box whose front face is at x (its part above visible_from)."""
    z0 = SUPPORT + 0.004 + visible_from
    parts = [front_face(x, y - width / 2, y + width / 2, z0, SUPPORT + height)]
    if top:
        parts.append(top_rows(x, x + depth, y - width / 2, y + width / 2, SUPPORT + height))
    return np.vstack(parts)


def parts(points, params=None):
    return split_points(points, params or SplitParams())


@pytest.mark.parametrize("kind", [(0.06, 0.06, 0.14), (0.064, 0.064, 0.13), (0.06, 0.12, 0.22),
                                  (0.05, 0.065, 0.17)])
def test_one_object_stays_one(kind):
    depth, width, height = kind
    pts = upright(0.52, 0.0, depth, width, height, top=height < 0.19)
    assert len(parts(pts)) == 1


def test_side_by_side_objects_split_at_an_empty_strip_across():
    left = upright(0.52, -0.04, 0.06, 0.06, 0.14)
    right = upright(0.52, -0.01 + 0.01 + 0.032, 0.064, 0.064, 0.14)  # 1 cm apart, as high
    pts = np.vstack([left, right])
    found = parts(pts)
    assert len(found) == 2
    sizes = sorted(len(p) for p in found)
    assert sizes == sorted([len(left), len(right)])
    # A strip narrower than the gap parameter (3 mm against 5 mm) is taken as sampling.
    close = np.vstack([left, upright(0.52, -0.01 + 0.003 + 0.032, 0.064, 0.064, 0.14)])
    assert len(parts(close)) == 1


def test_a_taller_object_behind_splits_at_the_height_step():
    front = upright(0.52, 0.0, 0.064, 0.064, 0.13)
    # 1 cm behind, 1 cm taller: only its face above the front one's top shows, and its top.
    back = upright(0.52 + 0.064 + 0.01, 0.005, 0.06, 0.06, 0.14, visible_from=0.125)
    found = parts(np.vstack([front, back]))
    assert len(found) == 2
    first = min(found, key=lambda p: p.min())
    assert set(first) == set(range(len(front)))


def test_a_lower_object_behind_splits_too():
    front = upright(0.52, 0.0, 0.06, 0.06, 0.17)
    back_top = top_rows(0.60, 0.66, -0.03, 0.03, SUPPORT + 0.13)  # only its top shows
    assert len(parts(np.vstack([front, back_top]))) == 2


def test_equal_heights_front_behind_split_only_when_longer_than_any_object():
    front = upright(0.52, 0.0, 0.064, 0.064, 0.13)
    near = upright(0.52 + 0.064 + 0.005, 0.0, 0.064, 0.064, 0.13, visible_from=0.13)
    assert len(parts(np.vstack([front, near]))) == 1  # 13.3 cm: one long object, maybe
    far = upright(0.52 + 0.064 + 0.03, 0.0, 0.064, 0.064, 0.13, visible_from=0.13)
    found = parts(np.vstack([front, far]))  # 15.8 cm: longer than the longest object
    assert len(found) == 2
    assert max(p.max() for p in found if p.min() == 0) < len(front)


def test_a_side_seen_edge_on_is_not_split_off():
    box = upright(0.52, 0.0, 0.06, 0.06, 0.17, top=False)
    # The side face seen nearly edge-on: two columns, 2 and 5 cm behind the front face,
    # their tops below the top edge (the top face's rim takes the last rows).
    columns = np.vstack([front_face(0.54, 0.03, 0.03, SUPPORT + 0.004, SUPPORT + 0.16),
                         front_face(0.57, 0.031, 0.031, SUPPORT + 0.004, SUPPORT + 0.16)])
    assert len(parts(np.vstack([box, columns]))) == 1


def test_split_labels_numbers_parts_in_order_and_keeps_noise():
    left = upright(0.52, -0.04, 0.06, 0.06, 0.14)
    right = upright(0.52, 0.045, 0.064, 0.064, 0.14)
    other = upright(0.60, 0.25, 0.06, 0.06, 0.14)
    pts = np.vstack([left, right, other, [[0.7, 0.0, 0.7]]])
    labels = np.concatenate([np.zeros(len(left) + len(right), int), np.ones(len(other), int), [-1]])
    out = split_labels(pts, labels, SplitParams())
    assert out[-1] == -1
    assert sorted(set(out[:-1].tolist())) == [0, 1, 2]
    assert (out[: len(left)] == 0).all()
    assert len(set(out[len(left): len(left) + len(right)].tolist())) == 1
    assert np.array_equal(out, split_labels(pts, labels, SplitParams()))  # deterministic


def test_split_neighbours_keeps_the_cloud_when_nothing_splits():
    pts = upright(0.52, 0.0, 0.06, 0.06, 0.14)
    colors = np.tile([0.2, 0.3, 0.8], (len(pts), 1))
    cloud, cols, counts = downsample(pts, colors, 0.005)
    from bt_clutter.perception.shelf import downsample_inverse

    _, _, _, inverse = downsample_inverse(pts, colors, 0.005)
    labels = np.zeros(len(cloud), dtype=np.int64)
    out = split_neighbours(pts, colors, inverse, labels, shelf_params())
    assert np.array_equal(out[0], cloud) and np.array_equal(out[2], counts)
    assert (out[3] == 0).all()
    # Two objects in one label: the voxels of each come back with their own label.
    two = np.vstack([pts, upright(0.52, 0.075, 0.06, 0.06, 0.14)])
    colors = np.tile([0.2, 0.3, 0.8], (len(two), 1))
    cloud, _, counts, inverse = downsample_inverse(two, colors, 0.005)
    cloud2, _, counts2, labels2 = split_neighbours(two, colors, inverse,
                                                   np.zeros(len(cloud), np.int64), shelf_params())
    assert sorted(set(labels2.tolist())) == [0, 1] and counts2.sum() == len(two)
    assert (cloud2[labels2 == 0, 1] < 0.04).all() and (cloud2[labels2 == 1, 1] > 0.04).all()


def test_a_sliver_below_an_occluders_edge_joins_its_object():
    """An upright box seen above a can and, in a thin strip, beside it near the support:
    two clusters of one colour 6 cm apart in height, one footprint."""
    from bt_clutter.perception.shelf import merge_fragments

    upper = front_face(0.60, -0.03, 0.03, SUPPORT + 0.12, SUPPORT + 0.17)
    sliver = front_face(0.605, 0.031, 0.031, SUPPORT + 0.005, SUPPORT + 0.05)[::10]
    pts = np.vstack([upper, sliver])
    colors = np.tile([0.2, 0.3, 0.8], (len(pts), 1))
    labels = np.concatenate([np.zeros(len(upper), int), np.ones(len(sliver), int)])
    kept = merge_fragments(pts, colors, labels, 0.5, 0.02, 0.05, sliver_points=0)
    assert len(set(kept.tolist())) == 2  # by their boxes in 3-D they are apart
    joined = merge_fragments(pts, colors, labels, 0.5, 0.02, 0.05, sliver_points=20)
    assert len(set(joined.tolist())) == 1
    # A cluster of many points is no sliver: it stays apart.
    big = front_face(0.605, 0.031, 0.06, SUPPORT + 0.005, SUPPORT + 0.05)
    pts = np.vstack([upper, big])
    labels = np.concatenate([np.zeros(len(upper), int), np.ones(len(big), int)])
    colors = np.tile([0.2, 0.3, 0.8], (len(pts), 1))
    assert len(set(merge_fragments(pts, colors, labels, 0.5, 0.02, 0.05, 20).tolist())) == 2


# Under depth noise (``noise`` > 0): heights scattered as the Kinect model scatters them
# (sigma 0.7 mm, the support's measured noise in the separation bench), with the stray
# points a noisy camera leaves behind an object's face.
SIGMA = 0.0007
NOISY = SplitParams(noise=SIGMA)


def noisy(points, seed=0):
    rng = np.random.default_rng(seed)
    return points + np.column_stack([np.zeros(len(points)), np.zeros(len(points)),
                                     rng.normal(0.0, SIGMA, len(points))])


def stray(x0, x1, y0, y1, per_slice=7, seed=1):
    """Pixels along a silhouette that read the background's depth: a few per 5 mm of
    depth, at any height below the object's top."""
    rng = np.random.default_rng(seed)
    xs = np.arange(x0, x1, 0.005)
    n = len(xs) * per_slice
    return np.column_stack([np.repeat(xs, per_slice) + rng.uniform(0, 0.004, n),
                            rng.uniform(y0, y1, n), rng.uniform(SUPPORT + 0.02, SUPPORT + 0.16, n)])


def test_stray_points_behind_a_face_do_not_cut_its_object_in_two():
    box = noisy(upright(0.52, 0.0, 0.05, 0.065, 0.17, top=False))
    pts = np.vstack([box, stray(0.535, 0.58, 0.0, 0.03)])
    assert len(split_points(pts, NOISY)) == 1


def test_a_taller_box_behind_a_can_splits_under_noise_despite_high_strays():
    can = upright(0.52, 0.0, 0.064, 0.064, 0.13)
    box = upright(0.52 + 0.064 + 0.01, 0.005, 0.06, 0.06, 0.14, visible_from=0.12)
    # Two pixels of the can read 6 mm high: its slice's maximum, not its top.
    high = np.array([[0.521, 0.0, SUPPORT + 0.136], [0.522, 0.01, SUPPORT + 0.136]])
    pts = np.vstack([noisy(can), high, noisy(box, seed=2)])
    found = split_points(pts, NOISY)
    assert len(found) == 2
    first = min(found, key=lambda p: p.min())
    assert set(first) >= set(range(len(can)))


def test_a_yawed_face_across_slices_is_not_cut():
    """A front face turned 0.15 rad spans two slices of 5 mm; under noise the lower-
    reading one must not split off (a cut only where a face begins)."""
    face = front_face(0.0, -0.03, 0.03, SUPPORT + 0.004, SUPPORT + 0.14)
    face[:, 0] = 0.52 + 0.15 * (face[:, 1] + 0.03)
    face[face[:, 0] < 0.524, 2] -= 0.004 * (face[face[:, 0] < 0.524, 2] > SUPPORT + 0.135)
    assert len(split_points(noisy(face), NOISY)) == 1


def test_slice_tops_are_robust_to_a_few_high_points_only_under_noise():
    z = np.array([0.75, 0.75, 0.749, 0.748, 0.76, 0.761, 0.70, 0.70, 0.70])
    slices = np.array([0, 0, 0, 0, 0, 0, 1, 1, 1])
    assert _slice_tops(z, slices, 2, NOISY).tolist() == [0.75, 0.70]
    assert _slice_tops(z, slices, 2, SplitParams()).tolist() == [0.761, 0.70]


def test_a_face_begins_a_run_of_adjacent_slices_holding_enough_points():
    counts = np.array([300, 120, 12, 20, 25, 15, 400])
    edges = np.array([0, 1, 4, 12, 13, 14, 20])
    assert _face_begins(counts, edges, 50).tolist() == [True, False, False, True, False,
                                                        False, True]


def test_clusters_on_one_footprint_merge_at_any_height_and_size():
    """A column of a box seen past a can's edge, cut off from the box's upper face by
    missing depth along the edge: many points, 4 cm below, within the box's footprint."""
    upper = front_face(0.60, -0.03, 0.03, SUPPORT + 0.12, SUPPORT + 0.17)
    column = front_face(0.60, -0.03, -0.025, SUPPORT + 0.04, SUPPORT + 0.08)
    upper[:, 0] += np.linspace(0.0, 0.004, len(upper))  # (depth scatters under noise)
    column[:, 0] += np.linspace(0.0, 0.01, len(column))
    pts = np.vstack([upper, column])
    colors = np.tile([0.2, 0.3, 0.8], (len(pts), 1))
    labels = np.concatenate([np.zeros(len(upper), int), np.ones(len(column), int)])
    assert len(set(merge_fragments(pts, colors, labels, 0.5, 0.02, 0.05, 20).tolist())) == 1


def test_a_cluster_a_few_millimetres_above_the_support_is_no_object():
    """Support pixels a noisy camera reads 4-5 mm up (where the back wall meets the board)
    cluster like a flat object; every object shows its top, 10 cm up or more."""
    from bt_clutter.perception.shelf import _boxes

    box = upright(0.52, 0.0, 0.06, 0.06, 0.14)
    rng = np.random.default_rng(0)
    patch = np.column_stack([rng.uniform(0.68, 0.76, 40), rng.uniform(-0.35, -0.26, 40),
                             SUPPORT + rng.uniform(0.004, 0.006, 40)])
    pts = np.vstack([box, patch])
    colors = np.tile([0.2, 0.3, 0.8], (len(pts), 1))
    labels = np.concatenate([np.zeros(len(box), int), np.ones(len(patch), int)])
    objects, _ = _boxes(pts, colors, np.ones(len(pts)), labels, SUPPORT, shelf_params(),
                        noise=SIGMA)
    assert len(objects) == 1 and objects[0].measured_hi[2] > SUPPORT + 0.13
    kept, _ = _boxes(pts, colors, np.ones(len(pts)), labels, SUPPORT,
                     shelf_params(min_object_height=0.0), noise=SIGMA)
    assert len(kept) == 2


def _turned(points, yaw, about):
    c, s = np.cos(yaw), np.sin(yaw)
    xy = points[:, :2] - about
    out = points.copy()
    out[:, 0] = about[0] + c * xy[:, 0] - s * xy[:, 1]
    out[:, 1] = about[1] + s * xy[:, 0] + c * xy[:, 1]
    return out


def test_a_turned_cereal_box_with_stray_pixels_stays_one():
    """A 12 x 6 cm cereal box turned 0.46 rad (a push turns it) spans 13.4 cm across the
    view, and stray pixels along its silhouette a centimetre more: longer across than the
    longest object, but not along its own axes (issue 23: cut in two, a push-only box and
    a sliver in front of what it hid, the search ended with no valid moves)."""
    front = front_face(0.52, -0.06, 0.06, SUPPORT + 0.004, SUPPORT + 0.22)
    side = front_face(0.0, 0.52, 0.58, SUPPORT + 0.004, SUPPORT + 0.22)[:, [1, 0, 2]]
    side[:, 1] = 0.06  # the side face at the box's +y end, 6 cm deep
    box = _turned(np.vstack([front, side]), 0.46, np.array([0.55, 0.0]))
    ends = box[np.argsort(box[:, 1])[[0, -1]]]
    strays = np.vstack([ends[0] + [0.0, -0.008, 0.0], ends[1] + [0.0, 0.01, -0.05],
                        ends[1] + [0.0, 0.012, -0.1]])
    pts = noisy(np.vstack([box, strays]))
    assert np.ptp(pts[:, 1]) > SplitParams().max_length  # across the view: "too long"
    assert len(split_points(pts, NOISY)) == 1
    # Two boxes one behind the other are as long along their own axes: still two.
    pair = np.vstack([upright(0.52, 0.0, 0.064, 0.064, 0.13),
                      upright(0.52 + 0.064 + 0.03, 0.0, 0.064, 0.064, 0.13, visible_from=0.13)])
    assert len(split_points(_turned(pair, 0.3, np.array([0.6, 0.0])), SplitParams())) == 2
