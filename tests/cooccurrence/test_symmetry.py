"""Exchangeable categories share a solve: the permuted marginals are the direct solve's."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context, load_context
from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import PairwiseMRF, grid_mrf
from bt_clutter.cooccurrence.solver import FallbackSettings, Solver
from bt_clutter.cooccurrence.symmetry import canonical, exchangeable_classes


def test_classes_of_the_shipped_contexts_are_their_groups() -> None:
    for name in ("default", "thesis-levels"):
        mrf = grid_mrf(load_context(name), 2, 2)
        assert exchangeable_classes(mrf) == ((1, 2, 3), (4, 5))
    # a category in no group is exchangeable with another such one, not with grouped ones
    m = ContextModel.build(["A", "B", "C", "D"], groups=[["A", "B"]])
    assert exchangeable_classes(grid_mrf(m, 2, 2)) == ((1, 2), (3, 4))


def test_canonical_renames_in_order_of_first_mention() -> None:
    classes = ((1, 2, 3), (4, 5))
    e = Evidence({5: 3, 2: 5, 7: 1, 8: 3, 0: 0}, frozenset({4}))
    c, sigma = canonical(e, classes, 6)
    # cell 5 names 3 first in its class (-> 1), then cell 7 names 1 (-> 2); cell 2's 5 -> 4
    assert c.known == {0: 0, 2: 4, 5: 1, 7: 2, 8: 1} and c.occupied == frozenset({4})
    assert sigma.tolist() == [0, 2, 3, 1, 5, 4]
    assert sorted(sigma.tolist()) == list(range(6))
    # renaming twice changes nothing
    assert canonical(c, classes, 6)[0].key() == c.key()


def test_renamed_evidence_gets_the_permuted_marginals() -> None:
    model = load_context("thesis-levels")
    mrf = grid_mrf(model, 2, 3)
    base = Evidence({1: 0}, frozenset({2}))
    renamed = [base.with_state(0, q) for q in range(1, 6)]
    shared = Solver(mrf)
    direct = Solver(mrf, symmetry=False)
    got = shared.solve_many(renamed)
    assert shared.stats.solves == 2 and shared.stats.symmetric == 3  # one per class
    for e, r in zip(renamed, got, strict=True):
        ref = direct.solve(e).marginals
        assert np.abs(r.marginals - ref).max() < 1e-9
        # and LBP's accuracy is that of the direct solve (docs/contextual-accuracy.md)
        exact = exact_marginals(mrf, e.allowed(6, 6))
        assert np.abs(r.marginals - exact).max() == pytest.approx(np.abs(ref - exact).max(),
                                                                   abs=1e-9)
    # a belief depends on its evidence alone: the same answer whichever is solved first
    other = Solver(mrf)
    for e, r in zip(renamed[::-1], other.solve_many(renamed[::-1]), strict=True):
        assert np.array_equal(r.marginals, got[renamed.index(e)].marginals)


def test_no_sharing_without_exchangeable_categories() -> None:
    mrf = grid_mrf(default_context(), 2, 2)
    tables = mrf.tables.copy()
    tables[:, 1, 1] *= 1.1  # Mugs like Mugs more than Bowls like Bowls
    skewed = PairwiseMRF(4, 6, mrf.pairs, tables, mrf.table_index, 2, 2, mrf.distances)
    assert exchangeable_classes(skewed) == ((2, 3), (4, 5))
    s = Solver(skewed)
    s.solve_many([Evidence({0: q}) for q in range(1, 6)])
    assert (s.stats.solves, s.stats.symmetric) == (3, 2)


def test_a_shared_fallback_counts_for_each_evidence_set() -> None:
    """Fallback counts are per evidence set, as without sharing: metrics stay comparable."""
    mrf = grid_mrf(load_context("thesis-levels"), 3, 3)
    sets = [Evidence({0: 4}, frozenset({1, 2})), Evidence({0: 5}, frozenset({1, 2}))]
    fallback = FallbackSettings(sweeps=50, burn_in=10, chains=4)
    shared, alone = Solver(mrf, fallback=fallback), Solver(mrf, fallback=fallback, symmetry=False)
    a, b = shared.solve_many(sets)
    assert a.method == b.method == "gibbs"
    assert np.array_equal(b.marginals, a.marginals[:, [0, 1, 2, 3, 5, 4]])
    for s in (shared, alone):
        s.solve_many(sets)
    assert (shared.stats.nonconverged, shared.stats.gibbs) == (2, 2) == \
        (alone.stats.nonconverged, alone.stats.gibbs)
    assert (shared.stats.solves, shared.stats.symmetric, alone.stats.solves) == (1, 1, 2)
