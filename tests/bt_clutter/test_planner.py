"""Algorithm 1 planner: hand-built grids with known answers, and a brute-force oracle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bt_clutter.planners.exploration import (
    THESIS_READING,
    Knowledge,
    Reading,
    best_plan,
    min_informative_horizon,
    plan_adaptive,
    plan_fixed,
    plan_random,
    simulate,
    valid_moves,
)


def test_single_move_reveals_the_column_behind_it() -> None:
    k = Knowledge.parse("""
        ? ? .
        ? ? .
        o o .
    """)
    r = best_plan(k, 1)
    assert r.gain == 2
    assert len(r.moves) == 1
    src, dst = r.moves[0]
    assert src in ((0, 0), (0, 1)) and dst[1] == 2
    assert simulate(k, r.moves) == 2


def test_two_moves_open_two_columns() -> None:
    k = Knowledge.parse("""
        ? ? . .
        ? ? . .
        o o . .
    """)
    assert best_plan(k, 1).gain == 2
    r = best_plan(k, 2)
    assert r.gain == 4 and len(r.moves) == 2
    assert simulate(k, r.moves) == 4
    # the first move must not block the column the second one opens
    assert r.moves[0][1][1] != r.moves[1][0][1]


def test_known_object_behind_needs_horizon_two() -> None:
    # Column 0: a visible object in front of a known object hiding an unknown cell.
    k = Knowledge.parse("""
        ? .
        o .
        o .
    """)
    assert best_plan(k, 1).gain == 0
    assert min_informative_horizon(k, 10) == 2
    r = plan_adaptive(k, 1)
    assert (r.gain, r.horizon, r.horizons_tried) == (1, 2, (1, 2))
    assert r.moves[0][0] == (0, 0) and r.moves[1][0] == (1, 0)


def test_shortest_plan_among_equal_gain() -> None:
    k = Knowledge.parse("""
        ? .
        o .
    """)
    r = best_plan(k, 4)
    assert r.gain == 1 and len(r.moves) == 1


def test_guaranteed_model_counts_only_the_first_unknown_cell() -> None:
    k = Knowledge.parse("""
        ? .
        ? .
        o .
    """)
    assert best_plan(k, 1, "optimistic").gain == 2
    assert best_plan(k, 1, "guaranteed").gain == 1


def test_no_valid_moves_is_exhausted() -> None:
    full_front = Knowledge.parse("""
        ? ?
        o o
    """)
    assert valid_moves(full_front) == []
    r = plan_adaptive(full_front, 2)
    assert r.exhausted and r.gain == 0 and r.moves == ()
    assert plan_fixed(full_front).exhausted


def test_moves_that_never_reveal_anything_are_exhausted() -> None:
    # One column: objects can shuffle forward but nothing behind can ever be seen.
    k = Knowledge.parse("""
        ?
        o
        .
    """)
    assert valid_moves(k) == [((1, 0), (0, 0))]
    assert min_informative_horizon(k, 20) is None
    assert plan_adaptive(k, 1).exhausted


def test_fixed_horizon_stops_where_adaptive_goes_on() -> None:
    k = Knowledge.parse("""
        ? .
        o .
        o .
    """)
    assert plan_fixed(k, 1).gain == 0 and plan_fixed(k, 1).exhausted
    assert plan_adaptive(k, 1).gain == 1


def test_random_plan_is_valid_and_seeded() -> None:
    k = Knowledge.parse("""
        ? ? . ?
        o ? . o
        o o . .
    """)
    a = plan_random(k, 3, np.random.default_rng(5))
    b = plan_random(k, 3, np.random.default_rng(5))
    assert a.moves == b.moves and len(a.moves) == 3
    assert simulate(k, a.moves) == a.gain


def test_invalid_move_is_rejected_by_simulate() -> None:
    k = Knowledge.parse("""
        o .
        o .
    """)
    with pytest.raises(ValueError):
        simulate(k, [((1, 0), (0, 1))])  # (1, 0) is occluded by (0, 0)


# --- brute force oracle: a straightforward re-implementation on cell lists -------------

def _brute(k: Knowledge, horizon: int, model: str) -> int:
    rows, cols = k.rows, k.cols
    state = {(r, c): k.state((r, c)) for r in range(rows) for c in range(cols)}

    def moves(s: dict) -> list:
        srcs, dsts = [], []
        for c in range(cols):
            for r in range(rows):
                if s[(r, c)] == "occupied":
                    srcs.append((r, c))
                    break
                if s[(r, c)] == "free":
                    dsts.append((r, c))
                    continue
                break
        return [(a, b) for a in srcs for b in dsts]

    def revealed(s: dict) -> set:
        seen = set()
        for c in range(cols):
            for r in range(rows):
                v = s[(r, c)]
                if v == "occupied":
                    break
                if v == "unknown":
                    seen.add((r, c))
                    if model == "guaranteed":
                        break
        return seen

    def go(s: dict, rev: frozenset, depth: int) -> int:
        best = len(rev)
        if depth == 0:
            return best
        for a, b in moves(s):
            t = dict(s)
            t[a], t[b] = "free", "occupied"
            # cells revealed earlier stay counted (in the guaranteed model a revealed
            # cell still blocks the view behind it: revealed() stops at it)
            best = max(best, go(t, frozenset(rev | revealed(t)), depth - 1))
        return best

    initially = revealed(state)  # cells visible now are not gain
    return go(state, frozenset(initially), horizon) - len(initially)


@st.composite
def knowledge(draw: st.DrawFn) -> Knowledge:
    """Consistent knowledge: what a front view accumulates over a random world."""
    rows = draw(st.integers(2, 3))
    cols = draw(st.integers(2, 3))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    objs = set(draw(st.lists(st.sampled_from(cells), unique=True, max_size=rows * cols - 1)))
    known = occupied = 0
    for c in range(cols):
        for r in range(rows):
            b = 1 << (r * cols + c)
            known |= b
            if (r, c) in objs:
                occupied |= b
                break
    return Knowledge(rows, cols, known, occupied)


@settings(max_examples=60, deadline=None)
@given(k=knowledge(), horizon=st.integers(1, 3), model=st.sampled_from(["optimistic", "guaranteed"]))
def test_gain_equals_brute_force(k: Knowledge, horizon: int, model: str) -> None:
    r = best_plan(k, horizon, model)
    assert r.gain == _brute(k, horizon, model)
    assert len(r.moves) <= horizon
    if r.moves:
        assert simulate(k, r.moves, model) == r.gain


# --- the thesis' reading: exact plan length, one look at the plan's end, PR2 rule ------

EXACT_END = Reading(plan_length="exact", observe="after_plan")


def _all_sequences(k: Knowledge, horizon: int) -> list:
    """Every valid sequence of exactly ``horizon`` moves (shorter when stuck)."""
    out = []

    def go(kk: Knowledge, seq: tuple) -> None:
        moves = valid_moves(kk)
        if len(seq) == horizon or not moves:
            out.append(seq)
            return
        for m in moves:
            src, dst = m
            nk = Knowledge(kk.rows, kk.cols, kk.known, kk.occupied ^ kk.bit(src) ^ kk.bit(dst))
            go(nk, (*seq, m))

    go(k, ())
    return out


@settings(max_examples=40, deadline=None)
@given(k=knowledge(), horizon=st.integers(1, 3), model=st.sampled_from(["optimistic", "guaranteed"]))
def test_exact_plans_at_the_end_equal_brute_force(k: Knowledge, horizon: int, model: str) -> None:
    r = best_plan(k, horizon, model, EXACT_END)
    seqs = _all_sequences(k, horizon)
    assert r.gain == max(simulate(k, s, model, EXACT_END) for s in seqs)
    assert len(r.moves) == max(len(s) for s in seqs)  # exactly H whenever H are possible
    assert simulate(k, r.moves, model, EXACT_END) == r.gain


def test_a_look_at_the_end_does_not_count_cells_hidden_again() -> None:
    # Moving the left object reveals its column; the best single move by the
    # per-move count then parks it back in front of the same column's cells.
    k = Knowledge.parse("""
        ? .
        ? .
        o .
    """)
    reveal_then_hide = (((0, 0), (0, 1)), ((0, 1), (0, 0)))
    assert simulate(k, reveal_then_hide) == 2
    assert simulate(k, reveal_then_hide, reading=EXACT_END) == 0
    r = best_plan(k, 2, reading=EXACT_END)
    assert r.gain == 2 and len(r.moves) == 2
    assert simulate(k, r.moves, reading=EXACT_END) == 2


def test_exact_length_pads_where_shortest_stops() -> None:
    k = Knowledge.parse("""
        ? .
        o .
    """)
    assert len(best_plan(k, 3).moves) == 1
    assert len(best_plan(k, 3, reading=Reading(plan_length="exact")).moves) == 3


def test_no_consecutive_moves_of_one_object() -> None:
    k = Knowledge.parse("""
        ? . .
        o . .
    """)
    for reading in (Reading(plan_length="exact", no_repeat=True),
                    Reading(plan_length="exact", observe="after_plan", no_repeat=True)):
        r = best_plan(k, 3, reading=reading)
        # one object only: after its move it may not move again, so the plan stops at 1
        assert len(r.moves) == 1 and r.gain == 1


def test_uniform_random_baseline_may_get_stuck() -> None:
    # Moving the left object forward in its column leaves no visible free cell (a
    # dead end); a uniform baseline takes it sometimes, the lively one never does.
    k = Knowledge.parse("""
        ? ?
        o ?
        . o
    """)
    stuck = {"lively": 0, "uniform": 0}
    for rule in stuck:
        for seed in range(40):
            r = plan_random(k, 1, np.random.default_rng(seed), reading=Reading(random_rule=rule))
            nk = k
            for src, dst in r.moves:
                nk = Knowledge(k.rows, k.cols, k.known, nk.occupied ^ k.bit(src) ^ k.bit(dst))
            stuck[rule] += not valid_moves(nk)
    assert stuck["lively"] == 0 < stuck["uniform"]
    assert THESIS_READING.random_rule == "uniform"


def test_readings_are_validated() -> None:
    with pytest.raises(ValueError, match="plan_length"):
        Reading(plan_length="longest")
    with pytest.raises(ValueError, match="observe"):
        Reading(observe="never")


def test_among_plans_of_equal_gain_the_shortest_wins() -> None:
    """One move reveals everything unknown; at horizon 3, plans that first shuffle the
    other objects reveal as much, and the planner keeps the one-move plan."""
    k = Knowledge.parse("""
        ? . .
        o . .
        . o .
    """)
    for h in (1, 2, 3):
        r = best_plan(k, h)
        assert r.gain == 1 and len(r.moves) == 1, h
