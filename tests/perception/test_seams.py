"""The seam test on footprint coordinates of breaks (perception.seams), without a camera."""

from __future__ import annotations

import numpy as np

from bt_clutter.perception.seams import has_seam, interior_breaks

W = 0.0318
L = 0.0636


def test_a_line_across_the_middle_is_a_seam():
    breaks = np.array([[0.001, -0.012], [-0.001, -0.002], [0.0, 0.009]])
    assert has_seam(breaks, W)


def test_breaks_along_an_edge_or_all_over_are_no_seam():
    edge = np.array([[u, -0.0128] for u in np.linspace(-0.02, 0.02, 9)])
    assert not has_seam(edge, W)  # in the middle band, but not across the footprint
    rng = np.random.default_rng(0)
    scattered = np.c_[rng.uniform(-0.028, 0.028, 80), rng.uniform(-0.012, 0.012, 80)]
    assert not has_seam(scattered, W)  # as many about either half's centre
    assert not has_seam(np.zeros((0, 2)), W)
    assert not has_seam(np.array([[0.0, -0.01], [0.0, 0.01]]), W)  # two pixels: too few


def test_interior_breaks_skip_the_edges():
    breaks = np.array([[0.0, 0.0], [0.0, W / 2 - 0.002], [L / 2 - 0.001, 0.0]])
    assert interior_breaks(breaks, L, W) == 1
    assert interior_breaks(np.zeros((0, 2)), L, W) == 0
