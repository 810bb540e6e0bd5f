"""The POMCP peer (planners/pomcp.py) on hand-built grids: it finds the target, is
deterministic, never proposes a refused move, and its particles follow the MRF."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.search_state import SearchState
from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.particles import gibbs_states
from bt_clutter.planners import pomcp_world as pw
from bt_clutter.planners.contextual import Action, decide
from bt_clutter.planners.pomcp import PomcpSettings, decide_pomcp, grid_of, particles

MODEL = default_context()
CSTAR = MODEL.state_of("Breakfast Drinks")
FAST = PomcpSettings(simulations=150, particles=40, burn_in=15)


class Truth:
    """A tiny ground-truth grid (cell index -> label) seen from the front, row 0 first."""

    def __init__(self, rows: int, cols: int, objects: dict[int, tuple[str, int]]) -> None:
        self.rows, self.cols = rows, cols
        self.at = {i: label for i, (label, _) in objects.items()}
        self.category = {label: c for label, c in objects.values()}
        self.held: str | None = None
        self.moved: list[tuple[tuple[int, int], tuple[int, int]]] = []

    def view(self, state: SearchState) -> SearchState:
        free, objs = [], {}
        for c in range(self.cols):
            for r in range(self.rows):
                i = r * self.cols + c
                if i in self.at:
                    objs[(r, c)] = self.at[i]
                    break
                free.append((r, c))
        s = state.observed(free=free, objects=objs, moved=self.moved, held=self.held)
        self.moved = []
        return s

    def act(self, state: SearchState, a: Action) -> SearchState:
        if a.kind == "categorize":
            for i in a.cells:
                label = self.at[i]
                state = state.with_category(label, self.category[label])
        elif a.kind == "relocate":
            src, dst = a.cells
            self.at[dst] = self.at.pop(src)
            self.moved.append((state.cell(src), state.cell(dst)))
        elif a.kind == "remove":
            self.held = self.at.pop(a.cells[0])
        else:
            assert self.held is not None
            self.at[a.cells[0]] = self.held
            self.held = None
        return state


def _world() -> Truth:
    # 2x3: front row two objects and a free cell, the target (a drink) behind the left one
    return Truth(2, 3, {0: ("a", MODEL.state_of("Breakfast Food")), 1: ("b", MODEL.state_of(
        "Mugs & Glasses")), 3: ("target", CSTAR), 4: ("c", MODEL.state_of("Mugs & Glasses"))})


def _search(truth: Truth, seed: int, max_actions: int = 12) -> tuple[bool, int]:
    state = truth.view(SearchState.empty(truth.rows, truth.cols, target_category=CSTAR))
    rng = np.random.default_rng(seed)
    moves = 0
    for _ in range(max_actions):
        if state.target_visible:
            return True, moves
        d = decide_pomcp(ContextualBelief.create(state, MODEL), rng, FAST)
        assert d.action is not None
        moves += d.action.is_move
        state = truth.view(truth.act(state, d.action))
    return state.target_visible, moves


def test_pomcp_finds_the_target_on_a_tiny_grid() -> None:
    found, moves = _search(_world(), seed=1)
    assert found and moves <= 3  # two columns hide unknown cells: at most one wrong guess


def test_pomcp_is_deterministic_from_the_seed() -> None:
    s = _world().view(SearchState.empty(2, 3, target_category=CSTAR))
    b = ContextualBelief.create(s, MODEL)
    one = decide_pomcp(b, np.random.default_rng(7), FAST)
    two = decide_pomcp(b, np.random.default_rng(7), FAST)
    assert one.actions == two.actions and one.alternatives == two.alternatives
    # through the planners' entry point too (plan_search's gain branch)
    d = decide(b, "pomcp", rng=np.random.default_rng(7))
    assert d.action is not None and d.branch == "gain"


def test_pomcp_never_proposes_a_refused_move() -> None:
    s = _world().view(SearchState.empty(2, 3, target_category=CSTAR))
    s = s.with_category("a", MODEL.state_of("Breakfast Food")).with_category(
        "b", MODEL.state_of("Mugs & Glasses"))  # nothing left to categorize: only moves
    refused: set = set()
    for _ in range(3):
        state = replace(s, refused=frozenset(refused))
        d = decide_pomcp(ContextualBelief.create(state, MODEL), np.random.default_rng(3), FAST)
        if d.action is None:
            break
        for a in d.alternatives:
            assert a.kind == "categorize" or state.move_key(a.kind, a.cells) not in refused
        refused.add(state.move_key(d.action.kind, d.action.cells))
    state = replace(s, refused=frozenset(refused))
    grid = grid_of(state)
    sim = particles(ContextualBelief.create(state, MODEL), 1, np.random.default_rng(0), 5)[0]
    labels = {o.origin: o.label for o in state.objects.values()}
    moves = [a for a in pw.actions(grid, sim) if a[0] in (pw.RELOCATE, pw.REMOVE)]
    for a in moves:
        kind = "relocate" if a[0] == pw.RELOCATE else "remove"
        assert (kind, labels[sim.at[a[1]]], a[1], a[2]) not in refused
    assert len(refused) >= 2


def test_particles_follow_the_mrf_given_the_evidence() -> None:
    """Gibbs particles' marginals against exact enumeration on 2x3 (first view: an
    object of unknown category, a categorized one, a free cell)."""
    mrf = grid_mrf(MODEL, 2, 3)
    s = SearchState.empty(2, 3, target_category=CSTAR).observed(
        free=[(0, 2), (1, 2)], objects={(0, 0): "a", (0, 1): "b"})
    s = s.with_category("b", MODEL.state_of("Mugs & Glasses"))
    allowed = s.evidence().allowed(mrf.n_vars, mrf.n_states)
    x = gibbs_states(mrf, allowed, np.random.default_rng(0), 3000, burn_in=20)
    freq = np.stack([(x == k).mean(axis=0) for k in range(mrf.n_states)], axis=1)
    exact = exact_marginals(mrf, allowed)
    assert np.abs(freq - exact).max() < 0.04
    assert (x[:, [2, 5]] == 0).all() and (x[:, 0] != 0).all()
    # the planner's particles: worlds consistent with what was seen, the target unseen
    sims = particles(ContextualBelief.create(s, MODEL), 50, np.random.default_rng(1), 10)
    assert sims and all(m.target in (3, 4) and m.x[m.target] == CSTAR for m in sims)
    assert all(m.at[0] == 0 and m.at[1] == 1 and m.at[2] == -1 for m in sims)


def test_pomcp_puts_objects_only_where_the_robot_reaches() -> None:
    """With ``placeable`` (the shelf: the front row) every relocation and replacement the
    model offers ends there."""
    s = replace(_world().view(SearchState.empty(2, 3, target_category=CSTAR)),
                placeable=frozenset({0, 1, 2}))
    sim = particles(ContextualBelief.create(s, MODEL), 1, np.random.default_rng(0), 5)[0]
    grid = grid_of(s)
    acts = pw.actions(grid, sim)
    assert all(a[2] in (0, 1, 2) for a in acts if a[0] == pw.RELOCATE)
    assert (pw.RELOCATE, 0, 5) not in acts and (pw.RELOCATE, 0, 2) in acts
