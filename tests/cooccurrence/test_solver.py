"""The solver never hands out a non-converged loopy-BP belief: damped retry, then Gibbs.

Oracles are independent of LBP: exact enumeration on 3x3 grids
(:func:`exact_marginals`). The evidence sets below are first views met in
sampled ``thesis-levels`` worlds (``bt-clutter bench contextual --accuracy``)
where LBP at the default settings keeps oscillating."""

from __future__ import annotations

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.search_state import SearchState
from bt_clutter.cooccurrence.context_file import load_context
from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.lbp import LBPSettings, loopy_bp
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.solver import FallbackSettings, Solver
from bt_clutter.planners.contextual import decide

THESIS = load_context("thesis-levels")
# State 4 (Breakfast Food) categorized at [0, 0], a free cell
# at [0, 1], objects of unknown category at [0, 2] and [1, 1].
DAMPING_HELPS = Evidence({1: 0, 0: 4}, frozenset({2, 4}))
NOTHING_CONVERGES = Evidence({0: 4}, frozenset({1, 2}))


def test_a_damped_retry_replaces_a_non_converged_solve() -> None:
    mrf = grid_mrf(THESIS, 3, 3)
    allowed = DAMPING_HELPS.allowed(9, 6)
    raw = loopy_bp(mrf, allowed)
    assert not raw.converged
    solver = Solver(mrf)
    r = solver.solve(DAMPING_HELPS)
    assert r.method == "lbp-damped" and r.fallback
    assert [a.converged for a in r.attempts] == [False, True]
    assert r.attempts[1].damping == 0.6
    # damping changes the result: another point than where the oscillation stopped
    assert np.abs(r.marginals - raw.marginals).max() > 0.1
    # a converged fixed point, the same as running the damped LBP directly
    direct = loopy_bp(mrf, allowed, LBPSettings(0.6, 1e-4, 1000))
    assert direct.converged and np.array_equal(direct.marginals, r.marginals)
    # and within the measured accuracy of LBP under these potentials
    assert np.abs(r.marginals - exact_marginals(mrf, allowed)).max() < 0.25
    assert (solver.stats.nonconverged, solver.stats.retried, solver.stats.gibbs) == (1, 1, 0)


def test_gibbs_solves_what_no_damping_does_and_is_close_to_exact() -> None:
    mrf = grid_mrf(THESIS, 3, 3)
    allowed = NOTHING_CONVERGES.allowed(9, 6)
    exact = exact_marginals(mrf, allowed)
    raw = loopy_bp(mrf, allowed)
    solver = Solver(mrf)
    r = solver.solve(NOTHING_CONVERGES)
    assert r.method == "gibbs" and not any(a.converged for a in r.attempts)
    err_raw = np.abs(raw.marginals - exact).max()
    err = np.abs(r.marginals - exact).max()
    assert err_raw > 0.2 and err < 0.08 and err < err_raw / 3
    assert r.spread < 0.05 and r.sweeps == 16 * 1000
    assert solver.stats.gibbs == 1 and solver.stats.gibbs_sweeps == r.sweeps


def test_the_fallback_depends_on_the_evidence_only() -> None:
    """Seeded by the evidence, capped in sweeps: two solvers, other orders, same floats."""
    mrf = grid_mrf(THESIS, 2, 3)
    settings = LBPSettings(max_iter=1)  # nothing converges: every solve falls back
    fb = FallbackSettings(dampings=(), chains=4, burn_in=5, sweeps=20)
    a, b = Solver(mrf, settings, fallback=fb), Solver(mrf, settings, fallback=fb)
    e1, e2 = Evidence({0: 0}), Evidence({0: 2}, frozenset({1}))
    first = a.solve(e1).marginals
    b.solve(e2)
    assert np.array_equal(b.solve(e1).marginals, first)
    assert not np.array_equal(a.solve(e2).marginals, first)


def test_no_decision_on_a_non_converged_belief() -> None:
    """LBP capped at one iteration never converges: every belief the planner sees, and
    every outcome it conditions on, comes from a fallback, and is counted."""
    state = SearchState.empty(2, 3, target_category=5).observed(
        free=[(0, 1), (1, 1)], objects={(0, 0): "obj0", (0, 2): "obj1"})
    fb = FallbackSettings(dampings=(0.6,), retry_max_iter=1, chains=4, burn_in=5, sweeps=20)
    belief = ContextualBelief.create(state, THESIS, LBPSettings(max_iter=1), fallback=fb)
    assert belief.inference.solve.method == "gibbs"
    d = decide(belief, "contextual-mc")
    assert d.action is not None and d.action.kind == "categorize"
    stats = belief.solver.stats
    # counted per evidence set: those answered by renaming a solved one count too
    assert d.fallbacks == d.solves + stats.symmetric > d.solves > 0
    assert stats.nonconverged == stats.gibbs == stats.solves + stats.symmetric
    assert all(r.method == "gibbs" for r in belief.solver._cache.values())


def test_categorization_moves_the_belief_as_exact_inference_does() -> None:
    """Categorizing the front-left object as one group or the other shifts P_Y between the
    two unseen cells; LBP (through the solver) shifts it the same way as enumeration."""
    model = load_context("default")
    state = SearchState.empty(2, 3, target_category=5).observed(
        free=[(0, 1), (1, 1)], objects={(0, 0): "obj0", (0, 2): "obj1"})
    mrf = grid_mrf(model, 2, 3)
    exact = Solver(mrf, method="exact")
    shifts = {}
    for name, solver in (("lbp", Solver(mrf)), ("exact", exact)):
        p = {}
        for q in (1, 4):  # Mugs & Glasses (other group), Breakfast Food (the target's group)
            s = state.with_category("obj0", q)
            p[q] = solver.infer(s.evidence(), s.unseen(), 5).p_y
        shifts[name] = (p[4] - p[1])[[3, 5]]
    assert np.abs(shifts["exact"]).max() > 0.05
    assert np.array_equal(np.sign(shifts["lbp"]), np.sign(shifts["exact"]))
