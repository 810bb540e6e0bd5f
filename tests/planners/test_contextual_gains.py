"""Gains of eq. 4.5 against a brute-force expectation over enumerated worlds."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.search_state import SearchState
from bt_clutter.cooccurrence.exact import exact_distribution
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.target import entropy
from bt_clutter.planners.contextual import GainModel

MODEL = ContextModel.build(["A", "B", "C"], groups=[["A", "B"]])


def state() -> SearchState:
    """2x3 seen from the front: objects at (0,0) and (0,2), (0,1) free; (1,1) seen
    free through it; (1,0) and (1,2) unseen. The target has category C (state 3)."""
    s = SearchState.empty(2, 3, target_category=3)
    return s.observed(free=[(0, 1), (1, 1)], objects={(0, 0): "obj0", (0, 2): "obj1"})


def brute_h(x: np.ndarray, p: np.ndarray, mask: np.ndarray, unseen: np.ndarray, t: int) -> float:
    """H(Y) of eq. 4.3-4.4 from the exact distribution restricted to ``mask``."""
    w = p * mask
    q = np.array([w[x[:, i] == t].sum() if unseen[i] else 0.0 for i in range(x.shape[1])])
    if q.sum() == 0:  # no unseen cell can hold c*: uniform over U (or nothing left)
        q = unseen.astype(float)
    return entropy(q / q.sum()) if q.sum() else 0.0


def brute_categorize(s: SearchState, cell: int) -> float:
    mrf = grid_mrf(MODEL, s.rows, s.cols)
    x, p = exact_distribution(mrf, s.evidence().allowed(mrf.n_vars, mrf.n_states))
    u = s.unseen()
    h = brute_h(x, p, np.ones(len(p)), u, s.target_category)
    w = s.object_at(cell).origin
    return sum(p[x[:, w] == q].sum() * (h - brute_h(x, p, x[:, w] == q, u, s.target_category))
               for q in (1, 2, 3) if p[x[:, w] == q].sum() > 0)


def brute_reveal(s: SearchState, order: list[int]) -> float:
    mrf = grid_mrf(MODEL, s.rows, s.cols)
    x, p = exact_distribution(mrf, s.evidence().allowed(mrf.n_vars, mrf.n_states))
    t, u = s.target_category, s.unseen()
    h = brute_h(x, p, np.ones(len(p)), u, t)
    gain = 0.0
    free_so_far = np.ones(len(p), bool)
    gone = u.copy()
    for k in order:
        gone = gone.copy()
        gone[k] = False
        occ = free_so_far & (x[:, k] > 0)
        if p[occ].sum() > 0:
            gain += p[occ].sum() * (h - brute_h(x, p, occ, gone, t))
        free_so_far = free_so_far & (x[:, k] == 0)
    if p[free_so_far].sum() > 0:
        gain += p[free_so_far].sum() * (h - brute_h(x, p, free_so_far, gone, t))
    return gain


@pytest.mark.parametrize("method,tol", [("exact", 1e-9), ("lbp", 0.05)])
def test_categorize_gain(method: str, tol: float) -> None:
    s = state()
    b = ContextualBelief.create(s, MODEL, method=method)
    g = GainModel(b)
    for cell in s.uncategorized_visible():
        assert g.categorize_gain(cell) == pytest.approx(brute_categorize(s, cell), abs=tol)
    out = g.categorize_outcomes(0)
    assert sum(p for _, p, _ in out) == pytest.approx(1.0)


@pytest.mark.parametrize("method,tol", [("exact", 1e-9), ("lbp", 0.05)])
def test_reveal_gain(method: str, tol: float) -> None:
    # a taller grid so that a column reveals two unknown cells in turn
    s = SearchState.empty(3, 2, target_category=3).observed(
        free=[(0, 1), (1, 1)], objects={(0, 0): "obj0", (2, 1): "obj1"})
    s = s.with_category("obj1", 3)
    assert s.reveal_order(0) == [2, 4]
    b = ContextualBelief.create(s, MODEL, method=method)
    g = GainModel(b)
    assert g.reveal_gain([2, 4]) == pytest.approx(brute_reveal(s, [2, 4]), abs=tol)
    assert sum(p for _, p, _ in g.reveal_outcomes([2, 4])) == pytest.approx(1.0)
    # with a categorized object the belief moved, and gains are not all zero
    assert abs(g.reveal_gain([2, 4])) > 1e-3


def front_row(categories: tuple[int, int, int]) -> SearchState:
    """2x4: objects of the given categories at (0,0), (0,2), (0,3), column 1 free, so
    the unseen cells are (1,0), (1,2), (1,3) (indices 4, 6, 7). Target category C."""
    s = SearchState.empty(2, 4, target_category=3).observed(
        free=[(0, 1), (1, 1)], objects={(0, 0): "obj0", (0, 2): "obj2", (0, 3): "obj3"})
    for label, c in zip(("obj0", "obj2", "obj3"), categories, strict=True):
        s = s.with_category(label, c)
    return s


def test_target_outcome_splits_occupied_outcomes() -> None:
    b = ContextualBelief.create(front_row((3, 1, 1)), MODEL, method="exact")
    plain = GainModel(b).reveal_outcomes([4])
    split = GainModel(b, target_outcome=True).reveal_outcomes([4])
    assert len(split) == len(plain) + 1
    assert sum(p for _, p, _ in split) == pytest.approx(1.0)
    assert split[0][0].endswith("target") and split[0][2] == 0.0  # found: no entropy left
    assert GainModel(b, True).reveal_gain([4]) > GainModel(b).reveal_gain([4])


def test_gain_can_be_negative_when_u_shrinks() -> None:
    """Found by enumeration: the C object at (0,0) makes (1,0) the likeliest target
    cell (P_Y 0.957); revealing it removes it from U whatever it holds, and what is
    left is spread over two cells — the thesis' move gain is negative for the move
    most likely to find the target. (The threshold branch handles this case.)"""
    b = ContextualBelief.create(front_row((3, 1, 1)), MODEL, method="exact")
    assert b.p_y[4] == pytest.approx(0.957, abs=1e-3)
    g = GainModel(b)
    assert g.reveal_gain([4]) == pytest.approx(-0.376, abs=1e-3)
    assert g.reveal_gain([6]) > 0 and g.reveal_gain([7]) > 0
    assert GainModel(b, target_outcome=True).reveal_gain([4]) > 0


def test_replace_and_empty_reveals_have_zero_gain() -> None:
    """A replace puts the held object into a visible free cell: it reveals nothing, so
    no plan ends in one (its gain is that of the empty reveal, 0), and the cells it
    leaves unseen are the ones before it."""
    from bt_clutter.planners.contextual import Action, apply, plans_at_horizon

    held = state().removed(0)  # obj0 in the second gripper
    b = ContextualBelief.create(held, MODEL, method="exact")
    assert GainModel(b).reveal_gain([]) == 0.0
    replaced = apply(held, Action("replace", (1,)))
    assert replaced.held is None and replaced.object_at(1).label == "obj0"
    assert replaced.unseen_cells() == held.unseen_cells()
    plans = plans_at_horizon(held, 2, None)
    assert plans and all(moves[-1].kind != "replace" for moves, _ in plans)
    assert any(a.kind == "replace" for moves, _ in plans for a in moves[:-1])


def test_a_two_cell_reveal_conditions_the_second_cell_on_the_first() -> None:
    """Eq. 4.7's chain: the second revealed cell is occupied with P(first free, second
    occupied), not P(first free) P(second occupied), and the unseen cells left over
    keep H(Y | outcome) > 0, so a wrong weighting changes the gain (a grid where
    every outcome leaves H = 0 cannot tell)."""
    s = SearchState.empty(3, 3, target_category=3).observed(
        free=[(0, 1), (1, 1)], objects={(0, 0): "obj0", (0, 2): "obj2", (2, 1): "obj1"})
    s = s.with_category("obj1", 3).with_category("obj2", 1)
    assert s.reveal_order(0) == [3, 6] and s.unseen_cells() == [3, 5, 6, 8]
    g = GainModel(ContextualBelief.create(s, MODEL, method="exact"))
    mrf = grid_mrf(MODEL, s.rows, s.cols)
    x, p = exact_distribution(mrf, s.evidence().allowed(mrf.n_vars, mrf.n_states))
    joint = p[(x[:, 3] == 0) & (x[:, 6] > 0)].sum()
    marginal = p[x[:, 3] == 0].sum() * p[x[:, 6] > 0].sum()
    assert abs(joint - marginal) > 1e-3  # the two cells are correlated here
    outcomes = {name: prob for name, prob, _ in g.reveal_outcomes([3, 6])}
    assert outcomes["6 occupied"] == pytest.approx(joint, abs=1e-9)
    assert outcomes["all free"] == pytest.approx(p[(x[:, 3] == 0) & (x[:, 6] == 0)].sum())
    assert all(h > 1e-3 for _, _, h in g.reveal_outcomes([3, 6]))
    assert g.reveal_gain([3, 6]) == pytest.approx(brute_reveal(s, [3, 6]), abs=1e-9)


def test_categorize_gain_of_a_moved_object_is_about_its_origin() -> None:
    """The MRF variable of an object is the cell it was first seen in (its origin),
    wherever it stands now: categorizing it conditions that variable."""
    s = state().relocated(0, 1)
    assert s.object_at(1).origin == 0
    g = GainModel(ContextualBelief.create(s, MODEL, method="exact"))
    assert g.categorize_gain(1) == pytest.approx(brute_categorize(s, 1), abs=1e-9)
    assert g.categorize_gain(1) > 1e-3
