"""Gibbs samples reproduce the MRF's pair statistics; worlds honour their constraints."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.exact import exact_distribution
from bt_clutter.cooccurrence.gibbs import GibbsChain, sample_world
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import grid_mrf


@pytest.mark.slow
def test_pair_statistics_match_the_potentials() -> None:
    """Empirical P(x_i, x_j) of every pair against exact enumeration (1x3, 2 categories)."""
    mrf = grid_mrf(ContextModel.build(["A", "B"], groups=[]), 1, 3)
    x, p = exact_distribution(mrf)
    samples = np.concatenate([GibbsChain(mrf, np.random.default_rng(s)).samples(1000, 50, 2)
                              for s in range(8)])
    for (i, j) in mrf.pairs:
        exact = np.zeros((3, 3))
        np.add.at(exact, (x[:, i], x[:, j]), p)
        emp = np.zeros((3, 3))
        np.add.at(emp, (samples[:, i], samples[:, j]), 1.0 / len(samples))
        assert np.abs(emp - exact).max() < 0.03, (i, j)


def test_same_category_neighbours_are_more_common_than_far() -> None:
    """Near same-category pairs (high) beat far same-category pairs (low)."""
    model = ContextModel.build(["A", "B", "C"], groups=[["A", "B"]])
    mrf = grid_mrf(model, 2, 4)
    s = np.concatenate([GibbsChain(mrf, np.random.default_rng(k)).samples(200, 100, 3)
                        for k in range(4)])
    near = mrf.distances <= model.bands[0]
    far = mrf.distances > model.bands[1]
    same = (s[:, mrf.pairs[:, 0]] == s[:, mrf.pairs[:, 1]]) & (s[:, mrf.pairs[:, 0]] > 0)
    assert same[:, near].mean() > 2 * same[:, far].mean()


def test_sample_world_is_seeded_and_constrained() -> None:
    mrf = grid_mrf(ContextModel.build(["A", "B"]), 3, 3)
    accept = lambda x: int(np.count_nonzero(x)) == 5  # noqa: E731
    a = sample_world(mrf, np.random.default_rng(3), burn_in=20, accept=accept)
    b = sample_world(mrf, np.random.default_rng(3), burn_in=20, accept=accept)
    assert a is not None and np.count_nonzero(a) == 5 and np.array_equal(a, b)
    assert sample_world(mrf, np.random.default_rng(3), burn_in=2, max_sweeps=3,
                        accept=lambda x: False) is None


def test_evidence_constrains_the_chain() -> None:
    mrf = grid_mrf(ContextModel.build(["A", "B"]), 2, 2)
    allowed = np.ones((4, 3), dtype=bool)
    allowed[0] = [False, False, True]
    s = GibbsChain(mrf, np.random.default_rng(0), allowed=allowed).samples(50, 5)
    assert np.all(s[:, 0] == 2)
