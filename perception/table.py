"""Object-cloud extraction (thesis 2.5.1): pass-through filter, table plane, objects above it.

The cloud is first cut to an approximate box around the table (known a
priori, like the thesis' "approximate bounding box"); the largest plane in it,
found by RANSAC, is the table top; the points a few millimetres above that
plane are the tabletop objects::

    keep = passthrough(points, lo, hi)
    plane, inliers = fit_table_plane(points[keep], rng=np.random.default_rng(0))
    above = height_above(points, plane) > 0.004

RANSAC is a seeded numpy implementation by default (exactly reproducible): it
draws its samples from a generator (the run's ``perception`` stream, see
:mod:`bt_clutter.seeds`) or from a fresh ``default_rng(seed)`` for an integer;
open3d's ``segment_plane`` is available as ``solver="open3d"``, but it is not
reproducible under multithreading even when seeded (see :func:`fit_table_plane`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeAlias

import numpy as np

# What RANSAC samples from: a generator (consumed), or an integer seed (a fresh
# ``default_rng(seed)`` per call: the same samples every call).
PlaneRandom: TypeAlias = int | np.random.Generator


def passthrough(points: np.ndarray, lo: Sequence[float] | np.ndarray,
                hi: Sequence[float] | np.ndarray) -> np.ndarray:
    """Boolean mask of the points inside the axis-aligned box ``[lo, hi]``, over the first
    ``len(lo)`` coordinates (two: a top-view cut of 3-D points). Column by column: several
    times faster than ``np.all`` over an (n, d) comparison, on the footprint splitter's
    many cuts."""
    keep = np.ones(len(points), dtype=bool)
    for axis in range(len(lo)):
        column = points[:, axis]
        keep &= (column >= float(lo[axis])) & (column <= float(hi[axis]))
    return keep


def plane_random(seed: int | None, rng: np.random.Generator | None) -> PlaneRandom:
    """What the plane RANSAC draws from: the pinned ``seed`` if set, else ``rng``."""
    if seed is not None:
        return int(seed)
    if rng is None:
        raise ValueError("no random stream for the plane RANSAC: pass rng= "
                         "(the observe node passes the run's perception stream) or pin "
                         "the 'seed' parameter")
    return rng


def ransac_samples(n: int, iterations: int, rng: PlaneRandom) -> np.ndarray:
    """``(iterations, 3)`` point indices in ``[0, n)``: the triples RANSAC tries."""
    generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(int(rng))
    return generator.integers(0, n, size=(iterations, 3))


def ransac_plane(points: np.ndarray, threshold: float, iterations: int,
                 rng: PlaneRandom) -> np.ndarray:
    """Seeded, vectorised RANSAC: the plane through 3 sampled points with the most inliers.

    All ``iterations`` hypotheses are scored at once (one matrix product);
    ties go to the first hypothesis, so the samples (``rng``) fix the result exactly.
    """
    idx = ransac_samples(len(points), iterations, rng)
    a, b, c = points[idx[:, 0]], points[idx[:, 1]], points[idx[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12
    if not ok.any():
        raise ValueError("degenerate cloud: no plane through any sampled triple")
    normals = normals[ok] / norms[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, a[ok])
    counts = (np.abs(points @ normals.T + offsets) < threshold).sum(axis=0)
    best = int(np.argmax(counts))
    return np.array([*normals[best], offsets[best]])


def refine_plane(points: np.ndarray) -> np.ndarray:
    """Least-squares plane ``(a, b, c, d)`` through ``points`` (smallest principal axis)."""
    center = points.mean(axis=0)
    d = points - center
    _, vecs = np.linalg.eigh(d.T @ d)
    normal = vecs[:, 0]
    return np.array([*normal, -float(normal @ center)])


def fit_table_plane(
    points: np.ndarray,
    *,
    distance_threshold: float = 0.003,
    iterations: int = 100,
    rng: PlaneRandom,
    max_points: int = 2000,
    solver: str = "numpy",
) -> tuple[np.ndarray, np.ndarray]:
    """Largest plane of ``points``: ``(a, b, c, d)`` with unit normal pointing up, and its inliers.

    RANSAC runs on an evenly strided subset of at most ``max_points`` points
    (the table dominates the cut cloud, so a subset finds it as surely and
    faster); the plane is then refined by least squares on the subset's
    inliers, and the inlier mask computed on all points.

    ``rng``: a generator the samples are drawn from, or an integer seed.
    ``solver="numpy"`` (default) is :func:`ransac_plane`. ``solver="open3d"``
    uses ``PointCloud.segment_plane`` after ``o3d.utility.random.seed``, as
    PCL-style pipelines do; but open3d 0.20's multithreaded RANSAC is *not*
    reproducible even when seeded (measured: 3 different planes in 20 calls on
    the same cloud and seed; cf. isl-org/Open3D#5647), which breaks the
    project's same-seed-same-run rule, hence the default.
    """
    if len(points) < 3:
        raise ValueError("too few points to fit the table plane")
    stride = max(1, len(points) // max_points)
    sample = points[::stride]
    if solver == "open3d":
        # Imported here: open3d is slow to import and needs libusb-1.0 at import time
        # (missing on a fresh Debian machine); the default solver does without it.
        import open3d as o3d

        seed = int(rng.integers(2**31)) if isinstance(rng, np.random.Generator) else int(rng)
        o3d.utility.random.seed(seed)
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sample))
        model, _ = cloud.segment_plane(
            distance_threshold=distance_threshold, ransac_n=3, num_iterations=iterations
        )
        plane = np.asarray(model, dtype=np.float64)
    elif solver == "numpy":
        plane = ransac_plane(sample, distance_threshold, iterations, rng)
    else:
        raise ValueError(f"unknown plane solver {solver!r} (expected 'numpy' or 'open3d')")
    plane = plane / np.linalg.norm(plane[:3])
    near = np.abs(sample @ plane[:3] + plane[3]) < distance_threshold
    if near.sum() >= 3:
        plane = refine_plane(sample[near])
    if plane[2] < 0:
        plane = -plane
    inliers = np.abs(points @ plane[:3] + plane[3]) < distance_threshold
    return plane, inliers


# Points this far below the plane are taken as its noise (nothing stands below a table).
NOISE_BAND = 0.02
# Median |N(0, 1)|: turns the median depth below the plane into a standard deviation.
HALF_NORMAL_MEDIAN = 0.6745


def plane_noise(points: np.ndarray, plane: np.ndarray, band: float = NOISE_BAND) -> float:
    """Robust standard deviation (m) of the surface points about ``plane``, measured on
    the points up to ``band`` below it: nothing stands below a table or a shelf board,
    so those are the surface's own noise, whatever stands on it (objects only add points
    above). 0 with no point below (a perfect render gives about 1e-6)."""
    h = height_above(points, plane)
    below = -h[(h < 0.0) & (h > -band)]
    if len(below) == 0:
        return 0.0
    return float(np.median(below)) / HALF_NORMAL_MEDIAN


# A surface noisier than this (m, :func:`plane_noise`) is seen by a noisy camera.
NOISELESS = 2e-4
# Under depth noise an object's extent runs from this percentile of its points to 100 minus it.
BOUND_PERCENTILE = 2.0


def point_bounds(points: np.ndarray, noise: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Low and high corners (3,) of ``points`` (N, 3): their minimum and maximum on
    perfect depth (``noise`` at most :data:`NOISELESS`), else the
    :data:`BOUND_PERCENTILE` percentiles: the extreme of hundreds of noisy points lies
    several sigma out, and a pixel at an object's edge may read its neighbour's depth."""
    if noise <= NOISELESS:
        return points.min(axis=0), points.max(axis=0)
    return (np.percentile(points, BOUND_PERCENTILE, axis=0),
            np.percentile(points, 100.0 - BOUND_PERCENTILE, axis=0))


def height_above(points: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Signed distance of each point from the plane (positive above the table)."""
    return points @ plane[:3] + plane[3]


def plane_z_at(plane: np.ndarray, x: float, y: float) -> float:
    """Height of the plane at ``(x, y)``."""
    a, b, c, d = (float(v) for v in plane)
    return -(a * x + b * y + d) / c
