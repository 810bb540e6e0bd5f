"""Dividing the object cloud into regions (thesis 2.5.1, Fig. 2.7).

A region is a maximal set of object points such that the minimum Euclidean
distance between any point of one region and any point of another exceeds
``gap``. That is exactly PCL's Euclidean cluster extraction: the connected
components of the graph linking points closer than ``gap``::

    labels = regions_by_gap(points, gap=0.02)   # (N,) region index, -1 = dropped noise

Why scipy's cKDTree and our own connected components rather than open3d's
``cluster_dbscan``: DBSCAN with ``min_points=1`` computes the same components,
but its labels depend on thread scheduling and it visits every point's full
``gap``-ball (~150 neighbours per point at 3 mm sampling: ~60 ms for 5k points).
Here, points are first linked at a short radius ``link`` (a few pixels of
sampling; few pairs, fast), and only the resulting blobs are merged when their
closest points are nearer than ``gap``. That gives exactly the components at
``gap`` (blobs are subsets of them), deterministic labels ordered by the first
point of each region, in a few milliseconds.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def _components(n: int, pairs: np.ndarray) -> np.ndarray:
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    if len(pairs) == 0:
        return np.arange(n, dtype=np.int64)
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), (n, n))
    _, labels = connected_components(graph, directed=False)
    return labels.astype(np.int64)


def radius_components(features: np.ndarray, radius: float) -> np.ndarray:
    """Connected components of the graph linking rows of ``features`` closer than ``radius``.

    Labels are 0..K-1, numbered in order of each component's first row.
    """
    n = len(features)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    pairs = cKDTree(features).query_pairs(radius, output_type="ndarray")
    return _relabel_in_order(_components(n, pairs))


def _relabel_in_order(labels: np.ndarray) -> np.ndarray:
    """Renumber labels >= 0 by first appearance (so results do not depend on graph internals)."""
    out = np.full_like(labels, -1)
    valid = labels >= 0
    if not valid.any():
        return out
    uniq, first = np.unique(labels[valid], return_index=True)
    rank = np.empty(len(uniq), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(uniq))
    out[valid] = rank[np.searchsorted(uniq, labels[valid])]
    return out


def drop_small(labels: np.ndarray, min_points: int) -> np.ndarray:
    """Set labels of components smaller than ``min_points`` to -1 and renumber in order."""
    if not np.any(labels >= 0):  # empty, or every point already unlabelled
        return labels
    counts = np.bincount(labels[labels >= 0])
    out = labels.copy()
    small = counts < min_points
    out[(labels >= 0) & small[np.clip(labels, 0, None)]] = -1
    return _relabel_in_order(out)


def min_distance(a: np.ndarray, tree_b: cKDTree, bound: float = np.inf) -> float:
    """Smallest distance between points ``a`` and the points of ``tree_b`` (inf beyond ``bound``)."""
    d, _ = tree_b.query(a, k=1, distance_upper_bound=bound)
    return float(np.min(d)) if len(d) else np.inf


def regions_by_gap(
    points: np.ndarray,
    gap: float = 0.02,
    link: float = 0.006,
    min_points: int = 10,
    z_scale: float = 0.5,
) -> np.ndarray:
    """Region label per point: components at distance ``gap``; regions under ``min_points`` -> -1.

    Blobs link points closer than ``link`` in ``(x, y, z_scale * z)`` (side
    faces are sampled sparsely in z); any such link is a true distance below
    ``link / z_scale``, which must not exceed ``gap`` so blobs stay inside
    regions. Blob pairs are tested exactly (closest points) only when their
    bounding boxes come within ``gap`` and they are not already joined.
    """
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    z_scale = max(z_scale, link / gap)
    blobs = radius_components(points * np.array([1.0, 1.0, z_scale]), link)
    k = int(blobs.max()) + 1
    order = np.argsort(blobs, kind="stable")
    starts = np.searchsorted(blobs[order], np.arange(k + 1))
    members = [order[starts[i] : starts[i + 1]] for i in range(k)]
    lo = np.array([points[m].min(axis=0) for m in members])
    hi = np.array([points[m].max(axis=0) for m in members])
    parent = list(range(k))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    trees: dict[int, cKDTree] = {}
    for i in range(k):
        sep = np.maximum(lo[i + 1 :] - hi[i], lo[i] - hi[i + 1 :])
        close = np.flatnonzero(np.linalg.norm(np.maximum(sep, 0.0), axis=1) < gap) + i + 1
        for j in close.tolist():
            ri, rj = find(i), find(j)
            if ri == rj:
                continue
            # Query the smaller blob against the larger one's tree.
            a, b = (i, j) if len(members[i]) <= len(members[j]) else (j, i)
            if b not in trees:
                trees[b] = cKDTree(points[members[b]])
            if min_distance(points[members[a]], trees[b], bound=gap) < gap:
                parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([find(i) for i in range(k)])
    labels = _relabel_in_order(roots[blobs])
    return drop_small(labels, min_points)
