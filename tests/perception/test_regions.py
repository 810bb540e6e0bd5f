"""Regions: points of different regions are at least ``gap`` apart, exactly."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist

from bt_clutter.perception.regions import drop_small, radius_components, regions_by_gap


def _brute_force(points: np.ndarray, gap: float) -> np.ndarray:
    n = len(points)
    adj = cdist(points, points) < gap
    labels = np.full(n, -1)
    k = 0
    for s in range(n):
        if labels[s] >= 0:
            continue
        stack = [s]
        labels[s] = k
        while stack:
            i = stack.pop()
            for j in np.flatnonzero(adj[i] & (labels < 0)):
                labels[j] = k
                stack.append(j)
        k += 1
    return labels


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), gap=st.floats(0.005, 0.05))
def test_regions_equal_components_at_gap(seed, gap):
    rng = np.random.default_rng(seed)
    points = rng.uniform(0, 0.2, (int(rng.integers(1, 120)), 3))
    labels = regions_by_gap(points, gap=gap, link=0.004, min_points=1)
    np.testing.assert_array_equal(labels, _brute_force(points, gap))


def test_two_clusters_apart_and_noise_dropped():
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 0.03, (200, 3))
    b = rng.uniform(0, 0.03, (200, 3)) + [0.06, 0, 0]  # >= 3 cm gap
    noise = np.array([[0.5, 0.5, 0.5]])
    labels = regions_by_gap(np.vstack([a, b, noise]), gap=0.02, min_points=5)
    assert set(labels[:200]) == {0} and set(labels[200:400]) == {1} and labels[400] == -1


def test_labels_numbered_by_first_point_and_small_dropped():
    pts = np.array([[1.0, 0, 0], [0, 0, 0], [1.001, 0, 0], [0.001, 0, 0], [5, 5, 5]])
    labels = radius_components(pts, 0.01)
    np.testing.assert_array_equal(labels, [0, 1, 0, 1, 2])
    np.testing.assert_array_equal(drop_small(labels, 2), [0, 1, 0, 1, -1])
