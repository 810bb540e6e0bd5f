"""Object-cloud extraction (thesis 2.5.1): pass-through filter, table plane, objects above it.

The cloud is first cut to an approximate box around the table (known a
priori, like the thesis' "approximate bounding box"); the largest plane in it,
found by RANSAC, is the table top; the points a few millimetres above that
plane are the tabletop objects::

    keep = passthrough(points, lo, hi)
    plane, inliers = fit_table_plane(points[keep], seed=0)
    above = height_above(points, plane) > 0.004

RANSAC is open3d's ``segment_plane``; it draws from open3d's global random
state, so :func:`fit_table_plane` seeds it (``o3d.utility.random.seed``) on
every call to keep results reproducible.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

try:  # open3d needs libusb at import time on a fresh machine (DESIGN.md section 7)
    import open3d as o3d
except ImportError:  # pragma: no cover - exercised only on a broken install
    o3d = None


def passthrough(points: np.ndarray, lo: Sequence[float], hi: Sequence[float]) -> np.ndarray:
    """Boolean mask of the points inside the axis-aligned box ``[lo, hi]``."""
    lo_a = np.asarray(lo, dtype=np.float64)
    hi_a = np.asarray(hi, dtype=np.float64)
    return np.all((points >= lo_a) & (points <= hi_a), axis=1)


def _ransac_numpy(
    points: np.ndarray, threshold: float, iterations: int, seed: int
) -> np.ndarray:  # pragma: no cover - fallback when open3d is unavailable
    rng = np.random.default_rng(seed)
    best, best_n = np.array([0.0, 0.0, 1.0, 0.0]), -1
    for _ in range(iterations):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        n = np.cross(b - a, c - a)
        norm = np.linalg.norm(n)
        if norm < 1e-12:
            continue
        n /= norm
        plane = np.array([*n, -float(n @ a)])
        count = int(np.sum(np.abs(points @ plane[:3] + plane[3]) < threshold))
        if count > best_n:
            best, best_n = plane, count
    return best


def fit_table_plane(
    points: np.ndarray,
    *,
    distance_threshold: float = 0.003,
    iterations: int = 200,
    seed: int = 0,
    max_points: int = 20000,
) -> tuple[np.ndarray, np.ndarray]:
    """Largest plane of ``points``: ``(a, b, c, d)`` with unit normal pointing up, and its inliers.

    RANSAC runs on an evenly strided subset of at most ``max_points`` points
    (the table dominates the cut cloud, so a subset finds it as surely and
    faster); the inlier mask is then computed on all points.
    """
    if len(points) < 3:
        raise ValueError("too few points to fit the table plane")
    stride = max(1, len(points) // max_points)
    sample = points[::stride]
    if o3d is not None:
        o3d.utility.random.seed(int(seed))
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sample))
        model, _ = cloud.segment_plane(
            distance_threshold=distance_threshold, ransac_n=3, num_iterations=iterations
        )
        plane = np.asarray(model, dtype=np.float64)
    else:  # pragma: no cover
        plane = _ransac_numpy(sample, distance_threshold, iterations, seed)
    plane = plane / np.linalg.norm(plane[:3])
    if plane[2] < 0:
        plane = -plane
    inliers = np.abs(points @ plane[:3] + plane[3]) < distance_threshold
    return plane, inliers


def height_above(points: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Signed distance of each point from the plane (positive above the table)."""
    return points @ plane[:3] + plane[3]


def plane_z_at(plane: np.ndarray, x: float, y: float) -> float:
    """Height of the plane at ``(x, y)``."""
    a, b, c, d = (float(v) for v in plane)
    return -(a * x + b * y + d) / c
