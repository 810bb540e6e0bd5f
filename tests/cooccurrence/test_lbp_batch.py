"""Batched loopy BP is the solo algorithm: every member gets its solo result.

A decision's conditioned solves run as one computation with a batch axis
(:func:`loopy_bp_batch`, :meth:`Solver.solve_many`). These tests hold each
member to its solo run: marginals and messages to 1e-12, the same iteration
count and convergence verdict, and the same fallback (damped retry, Gibbs) with
the same counts when a member does not converge. The solver runs this kernel with
``linear=False``; its default, the linear-domain kernel, is in ``test_lbp_linear.py``."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context, load_context
from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.lbp import LBPSettings, loopy_bp
from bt_clutter.cooccurrence.lbp_batch import loopy_bp_batch
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.solver import FallbackSettings, Solver

THESIS = load_context("thesis-levels")
# first views where LBP at the default settings oscillates (tests/cooccurrence/test_solver.py)
DAMPING_HELPS = Evidence({1: 0, 0: 4}, frozenset({2, 4}))
NOTHING_CONVERGES = Evidence({0: 4}, frozenset({1, 2}))


def random_evidence(rng: np.random.Generator, m: int, n_states: int, k: int) -> list[Evidence]:
    """``k`` evidence sets: each cell free, categorized, occupied or unknown at random."""
    out = []
    for _ in range(k):
        e = Evidence()
        for cell in range(m):
            r = rng.random()
            if r < 0.15:
                e = e.with_state(cell, 0)
            elif r < 0.3:
                e = e.with_state(cell, int(rng.integers(1, n_states)))
            elif r < 0.45:
                e = e.with_occupied(cell)
        out.append(e)
    return out


def same_result(a: object, b: object) -> None:
    assert a.iterations == b.iterations and a.converged == b.converged  # type: ignore[attr-defined]
    assert np.abs(a.marginals - b.marginals).max() < 1e-12  # type: ignore[attr-defined]
    assert np.abs(a.messages - b.messages).max() < 1e-12  # type: ignore[attr-defined]
    assert a.delta == pytest.approx(b.delta, rel=1e-9, abs=1e-15)  # type: ignore[attr-defined]


@pytest.mark.parametrize(("context", "rows", "cols"), [("default", 4, 5), ("thesis", 3, 3),
                                                       ("default", 6, 8)])
def test_each_member_gets_its_solo_result(context: str, rows: int, cols: int) -> None:
    model = default_context() if context == "default" else THESIS
    mrf = grid_mrf(model, rows, cols)
    evidences = random_evidence(np.random.default_rng(rows * cols), rows * cols, mrf.n_states,
                                12 if rows * cols < 40 else 4)
    masks = np.stack([e.allowed(mrf.n_vars, mrf.n_states) for e in evidences])
    solo = [loopy_bp(mrf, mask) for mask in masks]
    for window in (None, 1, 5):  # members leave and queued ones join mid-run
        batched = loopy_bp_batch(mrf, masks, window=window)
        assert len(batched) == len(masks)
        for r, ref in zip(batched, solo, strict=True):
            same_result(r, ref)
    # members stop at different iterations (the freezing is exercised)
    assert len({r.iterations for r in batched}) > 1


def test_non_converged_members_stop_at_max_iter_like_their_solo_runs() -> None:
    mrf = grid_mrf(THESIS, 3, 3)
    masks = np.stack([e.allowed(9, 6) for e in (DAMPING_HELPS, Evidence(), NOTHING_CONVERGES)])
    for settings in (LBPSettings(), LBPSettings(max_iter=5)):
        batched = loopy_bp_batch(mrf, masks, settings)
        for mask, r in zip(masks, batched, strict=True):
            same_result(r, loopy_bp(mrf, mask, settings))
    assert [r.converged for r in loopy_bp_batch(mrf, masks)] == [False, True, False]


def test_batch_refuses_a_bad_mask() -> None:
    mrf = grid_mrf(THESIS, 2, 2)
    masks = np.ones((2, 4, 6), dtype=bool)
    masks[1, 3] = False
    with pytest.raises(ValueError, match="evidence 1 leaves variable 3 no state"):
        loopy_bp_batch(mrf, masks)
    with pytest.raises(ValueError, match="must be"):
        loopy_bp_batch(mrf, np.ones((4, 6), dtype=bool))


def test_solve_many_matches_solve_with_fallbacks_and_counts() -> None:
    mrf = grid_mrf(THESIS, 3, 3)
    evidences = [DAMPING_HELPS, *random_evidence(np.random.default_rng(3), 9, 6, 6),
                 NOTHING_CONVERGES, DAMPING_HELPS]  # a repeat: solved once
    fallback = FallbackSettings(sweeps=50, burn_in=10, chains=4)
    solo = Solver(mrf, fallback=fallback, batch=False, symmetry=False)
    batched = Solver(mrf, fallback=fallback, symmetry=False, linear=False)
    one = [solo.solve(e) for e in evidences]
    many = batched.solve_many(evidences)
    for a, b in zip(one, many, strict=True):
        assert a.method == b.method and a.attempts == b.attempts
        assert np.abs(a.marginals - b.marginals).max() < 1e-12
    assert {r.method for r in many} >= {"lbp", "lbp-damped", "gibbs"}
    assert solo.stats == batched.stats
    assert many[0] is many[-1]
    # cached now: nothing solved again
    batched.solve_many(evidences)
    assert batched.stats == solo.stats


def test_solve_many_without_batching_and_exact() -> None:
    mrf = grid_mrf(THESIS, 2, 3)
    evidences = random_evidence(np.random.default_rng(5), 6, 6, 5)
    plain = Solver(mrf, batch=False, symmetry=False).solve_many(evidences)
    batched = Solver(mrf, linear=False).solve_many(evidences)
    exact = Solver(mrf, method="exact").solve_many(evidences)
    for a, b, c in zip(plain, batched, exact, strict=True):
        assert np.abs(a.marginals - b.marginals).max() < 1e-12
        assert c.method == "exact"
