"""Which points are top faces, which top faces form one level, and which way they turn.

Steps 1-2 of the footprint model (:mod:`perception.split`) and the orientations
step 3 tries::

    tops = top_face_mask(points, context, SplitParams())   # (N,) bool
    labels = plateaus(points[tops], SplitParams())         # (M,) plateau per top point
    candidate_angles(xy, SplitParams())                    # radians, modulo 90 degrees
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from bt_clutter.perception.regions import radius_components
from bt_clutter.perception.split.shapes import SplitParams


def top_face_mask(points: np.ndarray, others: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Points with nothing within ``top_radius`` (xy) rising ``top_rise`` above them."""
    pts = np.asarray(points, float)
    return top_faces(np.concatenate([pts, np.asarray(others, float).reshape(-1, 3)]),
                      prm)[:len(pts)]


def top_faces(allp: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Top-face flag of every row of ``allp`` (see :func:`top_face_mask`)."""
    pairs = cKDTree(allp[:, :2]).query_pairs(prm.top_radius, output_type="ndarray")
    out = np.ones(len(allp), dtype=bool)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        dz = allp[j, 2] - allp[i, 2]
        out[np.r_[i[dz > prm.top_rise], j[-dz > prm.top_rise]]] = False
    return out


def plateaus(points: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Plateau label of each (top) point: components linked in xy and in height."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    scale = prm.link / prm.link_dz
    return radius_components(np.c_[points[:, :2], points[:, 2] * scale], prm.link)


def levels(top: np.ndarray, labels: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Plateaus at one height (median within ``link_dz``) join: one brick's top face
    can show in several pieces around something lying on it."""
    if len(labels) == 0:
        return labels
    k = int(labels.max()) + 1
    med = np.array([float(np.median(top[labels == i, 2])) for i in range(k)])
    order = np.argsort(med)
    group = np.zeros(k, dtype=np.int64)
    g = 0
    for a, b in zip(order[:-1], order[1:], strict=True):
        group[b] = g = g + int(med[b] - med[a] > prm.link_dz)
    group[order[0]] = 0
    return group[labels]


def candidate_angles(xy: np.ndarray, prm: SplitParams, limit: int = 6) -> list[float]:
    """Orientations (modulo 90°, in [0, pi/2)) worth trying: long hull edges, principal axes."""
    found: list[tuple[float, float]] = []  # (weight, angle)
    if len(xy) >= 3:
        try:
            hull = xy[ConvexHull(xy).vertices]
        except (QhullError, ValueError):
            hull = xy
        edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        for e, n in zip(edges, lengths, strict=True):
            if n >= prm.min_edge:
                found.append((float(n), math.atan2(e[1], e[0]) % (math.pi / 2)))
        cov = np.cov((xy - xy.mean(0)).T)
        _, vecs = np.linalg.eigh(cov)
        found.append((0.0, math.atan2(vecs[1, 1], vecs[0, 1]) % (math.pi / 2)))
    if not found:
        return [0.0]
    merged: list[list[float]] = []  # [weight, angle]
    for w, a in sorted(found, key=lambda t: -t[0]):
        for m in merged:
            d = abs(a - m[1]) % (math.pi / 2)
            if min(d, math.pi / 2 - d) < math.radians(4.0):
                m[0] += w
                break
        else:
            merged.append([w, a])
    merged.sort(key=lambda m: -m[0])
    return [m[1] for m in merged[:limit]]


def blob_angles(xy: np.ndarray, prm: SplitParams, limit: int = 3) -> list[float]:
    """Candidate orientations of ``xy`` and of each of its blobs (points linked within
    ``link``): the outline of several separate bricks together shows none of their
    edges, each blob's outline shows its own brick's."""
    angles = candidate_angles(xy, prm, limit=limit)
    if len(xy) < 2 * prm.min_points:
        return angles
    blobs = radius_components(xy, prm.link)
    for b in range(int(blobs.max()) + 1):
        part = xy[blobs == b]
        if len(part) < prm.blob_min_points or len(part) == len(xy):
            continue
        for a in candidate_angles(part, prm, limit=prm.blob_angles):
            d = np.abs(np.asarray(angles) - a) % (math.pi / 2)
            if np.min(np.minimum(d, math.pi / 2 - d)) >= math.radians(1.0):
                angles.append(a)
    return angles
