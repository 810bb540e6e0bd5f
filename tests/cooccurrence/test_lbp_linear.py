"""The linear-domain batched kernel: the log kernel's fixed points, in the same iterations.

It damps arithmetically where the log kernel damps geometrically, so the two
stop at marginals a stopping tolerance apart, not bit for bit; what must hold
is that a linear result is a fixed point of the log-domain update (a log run
started from its messages stops at once, where it is), that it is exact on a
tree, and that its convergence verdict and iteration count track the log run's."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context, load_context
from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.lbp import LBPSettings, loopy_bp
from bt_clutter.cooccurrence.lbp_linear import Layout, fits, loopy_bp_linear_batch
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.solver import Solver

THESIS = load_context("thesis-levels")
NOTHING_CONVERGES = Evidence({0: 4}, frozenset({1, 2}))  # on 3x3 (tests/cooccurrence/test_solver.py)


def random_evidence(rng: np.random.Generator, m: int, n_states: int, k: int) -> list[Evidence]:
    """``k`` evidence sets, each cell free, categorized, occupied or unknown at random."""
    out = []
    for _ in range(k):
        known, occupied = {}, set()
        for cell, r in enumerate(rng.random(m)):
            if r < 0.3:
                known[cell] = 0 if r < 0.15 else int(rng.integers(1, n_states))
            elif r < 0.45:
                occupied.add(cell)
        out.append(Evidence(known, frozenset(occupied)))
    return out


def test_layout_groups_messages_by_table() -> None:
    mrf = grid_mrf(default_context(), 3, 4)
    layout = Layout(mrf)
    tables, index = mrf.directed
    m = mrf.n_vars
    for start, stop, table in layout.blocks:
        dst = layout.inverse.argsort()[start:stop] % m
        for p, j in zip(range(start, stop), dst, strict=True):
            assert np.array_equal(tables[index[layout.src[p], j]], table)
    p = np.arange(layout.messages)
    assert np.array_equal(layout.reverse[layout.reverse[p]], p)  # i -> j -> i


@pytest.mark.parametrize(("context", "rows", "cols"), [("default", 4, 5), ("thesis", 3, 3),
                                                       ("default", 6, 8)])
def test_linear_results_are_fixed_points_of_the_log_update(context: str, rows: int,
                                                           cols: int) -> None:
    model = default_context() if context == "default" else THESIS
    mrf = grid_mrf(model, rows, cols)
    evidences = random_evidence(np.random.default_rng(rows * cols), rows * cols, mrf.n_states,
                                10 if rows * cols < 40 else 3)
    masks = np.stack([e.allowed(mrf.n_vars, mrf.n_states) for e in evidences])
    tight = LBPSettings(tol=1e-9, max_iter=2000)
    for window in (None, 1, 3):
        for mask, r in zip(masks, loopy_bp_linear_batch(mrf, masks, window=window), strict=True):
            log = loopy_bp(mrf, mask)
            assert r.converged == log.converged
            if not r.converged:
                continue
            assert abs(r.iterations - log.iterations) <= max(3, log.iterations // 5)
            # from the linear messages, the log update moves by less than the tolerance
            again = loopy_bp(mrf, mask, init=r.messages)
            assert again.iterations == 1 and again.converged
            assert np.abs(again.marginals - r.marginals).max() < 1e-4
            # and both kernels, run to 1e-9, agree where the fixed point is unique here
            if np.abs(log.marginals - r.marginals).max() < 1e-2:
                a = loopy_bp_linear_batch(mrf, mask[None], tight)[0]
                b = loopy_bp(mrf, mask, tight)
                assert np.abs(a.marginals - b.marginals).max() < 1e-7


def test_exact_on_a_tree_and_refuses_what_it_cannot_do() -> None:
    mrf = grid_mrf(THESIS, 1, 2)  # one pair: loopy BP is exact
    masks = np.stack([Evidence().allowed(2, 6), Evidence({0: 3}).allowed(2, 6)])
    tight = LBPSettings(tol=1e-10)
    for mask, r in zip(masks, loopy_bp_linear_batch(mrf, masks, tight), strict=True):
        assert np.abs(r.marginals - exact_marginals(mrf, mask)).max() < 1e-9
    with pytest.raises(ValueError, match="no state"):
        loopy_bp_linear_batch(mrf, np.zeros((1, 2, 6), dtype=bool))
    assert fits(grid_mrf(THESIS, 6, 8)) and not fits(grid_mrf(THESIS, 18, 18))


def test_the_solver_falls_back_from_a_non_converged_linear_solve() -> None:
    """A set that no damping solves (test_lbp_batch) reaches Gibbs from the linear kernel too."""
    mrf = grid_mrf(THESIS, 3, 3)
    solver = Solver(mrf)
    assert solver._linear
    r = solver.solve_many([NOTHING_CONVERGES, Evidence()])
    assert r[0].method == "gibbs" and not r[0].attempts[0].converged
    assert r[1].method == "lbp"
    assert solver.stats.nonconverged == 1 and solver.stats.gibbs == 1
