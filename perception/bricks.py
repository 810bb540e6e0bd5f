"""Segmenting a region into bricks and measuring each one (thesis 2.5.1).

Duplos are single-coloured, so the spatial clustering takes colour into its
distance metric: points are linked when their distance in
``(x, y, s * z, w * chromaticity)`` space is below ``radius``. Chromaticity
(``rgb / sum(rgb)``) ignores shading, and with ``w = 0.1 m`` two palette
colours lie >= 2 cm apart in that space while one brick's shading varies by
< 0.1 mm, so touching bricks of different colours separate and a brick's own
faces stay together. Two touching bricks of the same colour may merge; the
thesis accepts that (the region then shows an over-long "brick", which
:mod:`perception.states` treats as clutter)::

    labels = color_clusters(points, colors)
    m = measure_brick(points[labels == 0], colors[labels == 0], table_z)
    m.yaw, m.extent, m.color, m.size

A brick's yaw is the principal axis of its top-view (XY) points (PCA); for a
nearly square footprint (a 2x2, where PCA's axis is arbitrary) it comes from
the minimum-area rectangle around the points instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from bt_clutter.domain.duplo import BRICK_HEIGHT
from bt_clutter.perception.palette import nearest_color, size_from_length
from bt_clutter.perception.regions import drop_small, min_distance, radius_components


def chromaticity(colors: np.ndarray) -> np.ndarray:
    """``rgb / (r + g + b)`` per row: colour without brightness (shading)."""
    s = np.sum(colors, axis=1, keepdims=True)
    return colors / np.maximum(s, 1e-6)


def color_components(
    points: np.ndarray,
    colors: np.ndarray,
    *,
    radius: float,
    color_weight: float,
    z_scale: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The clustering metric's features (N, 5) and the label of each point's component
    in it, however small (0..K-1 in order of first point): the fine clusters that
    :func:`attach_fragments` turns into bricks and the footprint splitter
    (:mod:`perception.split`) reads as they are. The defaults are
    :func:`color_clusters`'."""
    features = np.hstack(
        [points[:, :2], z_scale * points[:, 2:3], color_weight * chromaticity(colors)]
    )
    return features, radius_components(features, radius)


def attach_fragments(features: np.ndarray, labels: np.ndarray, *, min_points: int,
                     attach_radius: float) -> np.ndarray:
    """Components of :func:`color_components` -> brick labels: a component smaller than
    ``min_points`` is a fragment and joins the nearest big one within ``attach_radius``
    (in the same metric), or is dropped (-1)."""
    if len(labels) == 0:
        return labels
    counts = np.bincount(labels)
    big = counts >= min_points
    if big.all():
        return labels
    out = np.where(big[labels], labels, -1)
    if big.any():
        tree = cKDTree(features[out >= 0])
        owner = out[out >= 0]
        for frag in np.flatnonzero(~big):
            idx = np.flatnonzero(labels == frag)
            d, j = tree.query(features[idx], k=1, distance_upper_bound=attach_radius)
            hit = np.isfinite(d)
            if hit.any():
                out[idx] = owner[j[hit][np.argmin(d[hit])]]
    return drop_small(out, 1)


def color_clusters(
    points: np.ndarray,
    colors: np.ndarray,
    *,
    radius: float = 0.006,
    color_weight: float = 0.1,
    z_scale: float = 0.5,
    min_points: int = 20,
    attach_radius: float = 0.02,
) -> np.ndarray:
    """Brick label per point (0..K-1 in order of first point; -1 for unattached fragments).

    ``z_scale`` shrinks heights in the metric: the head camera sees a brick's
    side faces nearly edge-on, sampled only every 10-20 mm in z, while the top
    faces are sampled every ~3 mm. A side face that still splits off is a
    cluster smaller than ``min_points``: such a fragment joins the nearest
    brick of the same colour within ``attach_radius`` (in the same metric),
    or is dropped. :func:`color_components` then :func:`attach_fragments`, for a
    caller that needs only the bricks.
    """
    features, labels = color_components(points, colors, radius=radius,
                                        color_weight=color_weight, z_scale=z_scale)
    return attach_fragments(features, labels, min_points=min_points,
                            attach_radius=attach_radius)


def wrap_half_pi(angle: float) -> float:
    """Angle of an undirected axis in (-pi/2, pi/2]."""
    a = float(np.arctan2(np.sin(angle), np.cos(angle)))
    if a <= -np.pi / 2:
        a += np.pi
    elif a > np.pi / 2:
        a -= np.pi
    return a


def _extents_along(xy: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of the points in the frame rotated by ``yaw`` (columns: along, across)."""
    c, s = np.cos(yaw), np.sin(yaw)
    local = xy @ np.array([[c, -s], [s, c]])
    return local.min(axis=0), local.max(axis=0)


def min_area_rect_yaw(xy: np.ndarray) -> float:
    """Direction of the longer side of the minimum-area rectangle enclosing ``xy``."""
    try:
        hull = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):
        hull = xy
    edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    angles = np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2)
    best, best_area = 0.0, np.inf
    for a in np.unique(np.round(angles, 6)):
        lo, hi = _extents_along(hull, float(a))
        size = hi - lo
        area = float(size[0] * size[1])
        if area < best_area - 1e-12:
            best_area = area
            best = float(a) if size[0] >= size[1] else float(a) + np.pi / 2
    return wrap_half_pi(best)


def principal_yaw(xy: np.ndarray, square_ratio: float = 2.0) -> float:
    """Yaw of the top-view principal axis; min-area rectangle when the footprint is square-ish.

    A uniformly sampled 2x4 footprint has a variance ratio of 4 along/across,
    a 2x2 one of 1; ``square_ratio`` sits between.
    """
    if len(xy) < 3:
        return 0.0
    cov = np.cov((xy - xy.mean(axis=0)).T)
    evals, evecs = np.linalg.eigh(cov)
    if evals[0] <= 0 or evals[1] / evals[0] < square_ratio:
        return min_area_rect_yaw(xy)
    major = evecs[:, 1]
    return wrap_half_pi(float(np.arctan2(major[1], major[0])))


@dataclass(frozen=True)
class BrickMeasure:
    """What the points of one brick tell: pose, size and colour."""

    centroid: np.ndarray  # (3,): footprint centre; z = middle of the top brick layer
    yaw: float
    extent: np.ndarray  # (3,): length, width (top view, along/across yaw), height above table
    top_z: float
    color: str
    size: str
    bbox_min: np.ndarray
    bbox_max: np.ndarray


# The top of a noisy brick: the median of its points within this many standard deviations
# of the depth noise below its 95th-percentile height.
TOP_BAND_SIGMAS = 3.0
TOP_PERCENTILE = 95.0


def top_height(z: np.ndarray, noise: float = 0.0) -> float:
    """The height of a brick's top face from its points' heights ``z`` (N,): their
    maximum on perfect depth (``noise`` 0), else robust to a camera's depth noise of
    standard deviation ``noise`` (m): the highest point of ~100 noisy ones lies 2-3
    sigma above the face, and a push planned on it slides over the brick."""
    if noise <= 0.0:
        return float(z.max())
    ref = float(np.percentile(z, TOP_PERCENTILE))
    return float(np.median(z[z > ref - TOP_BAND_SIGMAS * noise]))


def measure_brick(points: np.ndarray, colors: np.ndarray, table_z: float,
                  noise: float = 0.0) -> BrickMeasure:
    """Measure one brick from its points (world frame) and colours; ``noise``: the depth
    noise's standard deviation (m; 0 for a perfect camera), see :func:`top_height`."""
    xy = points[:, :2]
    yaw = principal_yaw(xy)
    lo, hi = _extents_along(xy, yaw)
    length, width = (hi - lo).tolist()
    mid = (lo + hi) / 2.0
    c, s = np.cos(yaw), np.sin(yaw)
    center_xy = np.array([c * mid[0] - s * mid[1], s * mid[0] + c * mid[1]])
    top_z = top_height(points[:, 2], noise)
    height = top_z - table_z
    # Grasp height: the middle of the topmost brick layer (a brick is BRICK_HEIGHT tall).
    z = top_z - min(height, BRICK_HEIGHT) / 2.0
    return BrickMeasure(
        centroid=np.array([center_xy[0], center_xy[1], z]),
        yaw=yaw,
        extent=np.array([length, width, height]),
        top_z=top_z,
        color=nearest_color(colors.mean(axis=0)),
        size=size_from_length(length),
        bbox_min=points.min(axis=0),
        bbox_max=points.max(axis=0),
    )


# A brick's size is known when its points show at least this share of its footprint's
# top face (experiment perception: below it, a quarter of the size calls were wrong).
SIZE_FILL = 0.9
# A footprint sample is seen when a top-face point lies this close to it (m; the head
# camera's points lie ~3 mm apart on a top face).
FILL_RADIUS = 0.004
# Top-face points: within this of the brick's top (m), or 3 sigma of the depth noise.
TOP_BAND = 0.005


def footprint_fill(points: np.ndarray, top_z: float, center: np.ndarray, yaw: float,
                   length: float, width: float, noise: float = 0.0, n: int = 9) -> float:
    """Share of a ``length`` x ``width`` footprint (centre ``center``, long axis ``yaw``)
    whose top face the camera saw: of ``n`` x ``n`` samples over it, those with one of
    ``points`` (N, 3) near ``top_z`` within :data:`FILL_RADIUS`. A 2x4 half under another
    brick shows a full 2x2 and a half-filled 2x4; two 2x2s side by side, a full 2x4."""
    pts = np.asarray(points, float).reshape(-1, 3)
    top = pts[pts[:, 2] > top_z - max(TOP_BAND, 3.0 * noise), :2]
    if len(top) == 0:
        return 0.0
    g = (np.arange(n) + 0.5) / n - 0.5
    gu, gv = np.meshgrid(g * length, g * width)
    c, s = np.cos(yaw), np.sin(yaw)
    grid = np.c_[center[0] + c * gu.ravel() - s * gv.ravel(),
                 center[1] + s * gu.ravel() + c * gv.ravel()]
    d, _ = cKDTree(top).query(grid, k=1, distance_upper_bound=FILL_RADIUS)
    return float(np.mean(np.isfinite(d)))


def size_known(fill: float, threshold: float = SIZE_FILL) -> bool:
    """Whether a brick whose footprint shows ``fill`` of its top face has a known size:
    what the camera does not see of a footprint may be the rest of a longer brick (a
    2x2 call) or another brick (a 2x4 call); ``threshold`` 0 trusts every call."""
    return fill >= threshold


def neighbour_pairs(clouds: list[np.ndarray], gap: float = 0.01) -> list[tuple[int, int]]:
    """Pairs ``(i, j)``, i < j, of clouds whose closest points are nearer than ``gap``."""
    if not clouds:
        return []
    lo = np.array([c.min(axis=0) for c in clouds])
    hi = np.array([c.max(axis=0) for c in clouds])
    trees: dict[int, cKDTree] = {}
    pairs = []
    for i in range(len(clouds)):
        sep = np.maximum(lo[i + 1 :] - hi[i], lo[i] - hi[i + 1 :])
        close = np.flatnonzero(np.linalg.norm(np.maximum(sep, 0.0), axis=1) < gap) + i + 1
        for j in map(int, close):
            if j not in trees:
                trees[j] = cKDTree(clouds[j])
            if min_distance(clouds[i], trees[j], bound=gap) < gap:
                pairs.append((i, j))
    return pairs


def neighbour_counts(clouds: list[np.ndarray], gap: float = 0.01) -> np.ndarray:
    """For each cloud, how many others come closer than ``gap`` (close to or touching)."""
    counts = np.zeros(len(clouds), dtype=np.int64)
    for i, j in neighbour_pairs(clouds, gap):
        counts[i] += 1
        counts[j] += 1
    return counts
