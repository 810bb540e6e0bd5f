"""Loopy BP against exact enumeration: exact on trees, close on small loopy grids."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.lbp import LBPSettings, loopy_bp
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import PairwiseMRF, grid_mrf

TIGHT = LBPSettings(damping=0.5, tol=1e-12, max_iter=5000)


def three_categories(levels: tuple[float, float, float] | None = None) -> ContextModel:
    """The default context's potentials, on 3 categories (A, B correlated; C apart)."""
    d = default_context()
    lv = d.levels if levels is None else dict(zip(("high", "medium", "low"), levels, strict=True))
    return ContextModel.build(["A", "B", "C"], groups=[["A", "B"]], levels=lv,
                              free_free=d.free_free, free_object=d.free_object, bands=d.bands)


def test_one_pair_is_exact() -> None:
    rng = np.random.default_rng(0)
    mrf = PairwiseMRF.from_factors(2, np.array([[0, 1]]), rng.uniform(0.2, 5.0, (1, 4, 4)))
    r = loopy_bp(mrf, settings=TIGHT)
    assert r.converged
    assert np.abs(r.marginals - exact_marginals(mrf)).max() < 1e-9


def test_chain_with_evidence_is_exact() -> None:
    rng = np.random.default_rng(1)
    mrf = PairwiseMRF.from_factors(4, np.array([[0, 1], [1, 2], [1, 3]]),
                                   rng.uniform(0.2, 5.0, (3, 3, 3)))
    allowed = Evidence({2: 1}, frozenset({3})).allowed(4, 3)
    r = loopy_bp(mrf, allowed, TIGHT)
    assert np.abs(r.marginals - exact_marginals(mrf, allowed)).max() < 1e-9


@pytest.mark.parametrize("shape", [(2, 2), (2, 3), (3, 3)])
def test_grids_close_to_exact(shape: tuple[int, int]) -> None:
    """Default potentials on 3 categories: LBP stays within 0.25 of exact marginals.

    A loose bound on hand-picked evidence: the fully connected graph is strongly
    loopy and LBP overcounts evidence, it is an approximation here. The measured
    accuracy on the evidence searches meet is ``docs/contextual-accuracy.md``."""
    rows, cols = shape
    mrf = grid_mrf(three_categories(), rows, cols)
    m = rows * cols
    worst = 0.0
    for ev in (Evidence(), Evidence({0: 1}, frozenset({m - 1})), Evidence({0: 3, 1: 0})):
        allowed = ev.allowed(m, 4)
        r = loopy_bp(mrf, allowed, TIGHT)
        assert r.converged
        worst = max(worst, float(np.abs(r.marginals - exact_marginals(mrf, allowed)).max()))
    print(f"{rows}x{cols}: largest LBP marginal error {worst:.4f}")
    assert worst < 0.25


def test_stronger_potentials_are_worse() -> None:
    """4/1/0.25 (``thesis-levels``) puts LBP further off than 2/1/0.5 (``default``) on 2x2."""
    strong = grid_mrf(three_categories((4.0, 1.0, 0.25)), 2, 2)
    weak = grid_mrf(three_categories(), 2, 2)
    err = [np.abs(loopy_bp(g, settings=TIGHT).marginals - exact_marginals(g)).max()
           for g in (strong, weak)]
    assert err[0] > 2 * err[1]


def test_marginals_respect_evidence_and_normalise() -> None:
    mrf = grid_mrf(default_context(), 4, 5)
    ev = Evidence({0: 0, 3: 2}, frozenset({7}))
    r = loopy_bp(mrf, ev.allowed(20, 6))
    assert r.converged
    assert np.allclose(r.marginals.sum(axis=1), 1.0)
    assert r.marginals[0, 0] == 1.0 and r.marginals[3, 2] == 1.0 and r.marginals[7, 0] == 0.0


def test_settings_are_exposed() -> None:
    mrf = grid_mrf(default_context(), 4, 5)
    r = loopy_bp(mrf, settings=LBPSettings(damping=0.5, tol=1e-9, max_iter=2))
    assert r.iterations == 2 and not r.converged
    with pytest.raises(ValueError):
        LBPSettings(damping=1.0)
    with pytest.raises(ValueError, match="no state"):
        loopy_bp(mrf, np.zeros((20, 6), dtype=bool))
