"""Adaptive-horizon exploration of a grid (thesis chapter 3, Algorithm 1), pure.

The grid is seen from the front: row 0 is the row nearest the camera. Every
cell is *free*, *occupied* or *unknown* in the robot's knowledge
(:class:`Knowledge`); an object is visible (hence movable) when every cell in
front of it in its column is known free. A move takes a visible object to a
known-free cell whose column is clear in front of it (a visible free cell).
Objects are never removed.

The *information gain* of a move sequence is the number of unknown cells whose
state it reveals, simulated on the current knowledge: removing the object that
blocks a column reveals the unknown cells behind it. Two line-of-sight models
for unknown cells during that simulation:

* ``optimistic`` (default): unknown cells are assumed free, so the view runs
  on to the next *known* object — the planner prefers deep unknown columns;
* ``guaranteed``: only the first unknown cell counts (it is revealed whatever
  it holds); the view stops there.

Either way the first unknown cell behind an opened column really is revealed,
so every executed plan with gain > 0 reveals at least one cell and
exploration terminates.

:func:`best_plan` is an exact search of all sequences of at most ``H`` moves
with memoisation on the simulated state ``(object cells, revealed cells,
depth)``, so sequences that reach the same state (A then B vs B then A) are
searched once. Among plans of maximal gain it returns the shortest (trailing
moves with no gain are never executed), ties broken by a fixed enumeration
order, so it is deterministic.

    >>> k = Knowledge.parse('''
    ...     ? ?
    ...     ? ?
    ...     o .
    ... ''')
    >>> r = best_plan(k, 1)
    >>> r.gain, r.moves
    (2, (((0, 0), (0, 1)),))

The adaptive planner (:func:`plan_adaptive`) starts at ``H0``, increases the
horizon while every plan has zero gain, and reports ``exhausted`` when no
horizon can help (no valid move, or every sequence of moves reachable without
gain has been tried — :func:`min_informative_horizon`). Baselines:
:func:`plan_fixed` (never increases the horizon) and :func:`plan_random`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from bt_clutter.beliefs.grid import Cell, Knowledge, Move

GAIN_MODELS: tuple[str, ...] = ("optimistic", "guaranteed")
PLANNERS: tuple[str, ...] = ("adaptive", "fixed", "random")
PLAN_LENGTHS: tuple[str, ...] = ("shortest", "exact")
OBSERVE: tuple[str, ...] = ("after_each", "after_plan")
RANDOM_RULES: tuple[str, ...] = ("lively", "uniform")


@dataclass(frozen=True)
class Reading:
    """How the planner reads Algorithm 1 (the default departs from the text; see README).

    * ``plan_length``: ``shortest`` -- the shortest plan of maximal gain (moves that
      reveal nothing are not executed); ``exact`` -- a plan of exactly H moves, as
      Algorithm 1 executes (line 16) whenever H moves are possible;
    * ``observe``: ``after_each`` -- the robot looks after every move, so a cell one
      move reveals counts even when a later move hides it again; ``after_plan`` --
      it looks once after the whole plan (as the PR2 did), so the gain is what is
      visible at the plan's end;
    * ``no_repeat``: the PR2 rule (thesis 3.4.1 d): no two consecutive moves of one
      object within a plan;
    * ``random_rule`` (random baseline): ``lively`` skips moves that would leave
      no move at all; ``uniform`` picks uniformly among the valid moves, as the
      thesis says (and may then be stuck).
    """

    plan_length: str = "shortest"
    observe: str = "after_each"
    no_repeat: bool = False
    random_rule: str = "lively"

    def __post_init__(self) -> None:
        for name, value, allowed in (("plan_length", self.plan_length, PLAN_LENGTHS),
                                     ("observe", self.observe, OBSERVE),
                                     ("random_rule", self.random_rule, RANDOM_RULES)):
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")

    @property
    def default_search(self) -> bool:
        return (self.plan_length, self.observe, self.no_repeat) == ("shortest", "after_each", False)


# The project's default reading, and the thesis' literal one (experiment --thesis).
DEFAULT_READING = Reading()
THESIS_READING = Reading(plan_length="exact", observe="after_plan", random_rule="uniform")


@dataclass(frozen=True)
class PlanResult:
    """A planned move sequence and what the planner knows about it."""

    moves: tuple[Move, ...]
    gain: int  # simulated information gain of ``moves``
    horizon: int  # horizon the plan was searched with
    exhausted: bool = False  # no plan with gain exists at any horizon (stuck)
    states: int = 0  # search states expanded (effort)
    seconds: float = 0.0  # wall-clock planning time (for experiments only)
    horizons_tried: tuple[int, ...] = field(default_factory=tuple)


class _Search:
    """Memoised exact search over simulated states of one knowledge snapshot."""

    def __init__(self, k: Knowledge, model: str = "optimistic",
                 reading: Reading = DEFAULT_READING) -> None:
        if model not in GAIN_MODELS:
            raise ValueError(f"gain model must be one of {GAIN_MODELS}, got {model!r}")
        self.k = k
        self.reading = reading
        self.general_memo: dict[tuple[int, int, int, int],
                                tuple[int, int, tuple[tuple[int, int], ...]]] = {}
        self.known = k.known
        self.guaranteed = model == "guaranteed"
        self.colbits = [[1 << (r * k.cols + c) for r in range(k.rows)] for c in range(k.cols)]
        self.memo: dict[tuple[int, int, int], tuple[int, int, tuple[tuple[int, int], ...]]] = {}
        self.expand_memo: dict[int, tuple[list[tuple[int, int, int]], list[tuple[int, int]]]] = {}
        self.states = 0

    def expand(self, objs: int) -> tuple[list[tuple[int, int, int]], list[tuple[int, int]]]:
        """Movable objects ``(col, row, bit)`` and visible free cells ``(col, bit)``."""
        hit = self.expand_memo.get(objs)
        if hit is not None:
            return hit
        known = self.known
        srcs: list[tuple[int, int, int]] = []
        dsts: list[tuple[int, int]] = []
        for c, bits in enumerate(self.colbits):
            for r, b in enumerate(bits):
                if objs & b:
                    srcs.append((c, r, b))
                    break
                if known & b:
                    dsts.append((c, b))
                    continue
                break  # unknown: nothing behind it is usable
        self.expand_memo[objs] = (srcs, dsts)
        return srcs, dsts

    def reveal(self, c: int, r: int, objs: int, rev: int) -> tuple[int, int]:
        """Gain and new revealed mask when column ``c`` opens behind row ``r``."""
        gain = 0
        known = self.known
        for b in self.colbits[c][r + 1:]:
            if objs & b:
                break
            if known & b:
                continue
            if not rev & b:
                gain += 1
                rev |= b
            if self.guaranteed:
                break
        return gain, rev

    def solve(self, objs: int, rev: int, depth: int) -> tuple[int, int, tuple[tuple[int, int], ...]]:
        """Best ``(gain, length, moves)`` of at most ``depth`` moves from this state."""
        key = (objs, rev, depth)
        hit = self.memo.get(key)
        if hit is not None:
            return hit
        self.states += 1
        upper = (self.k.unknown & ~rev).bit_count()
        best: tuple[int, int, tuple[tuple[int, int], ...]] = (0, 0, ())
        srcs, dsts = self.expand(objs)
        for c, r, sb in srcs:
            g0, rev0 = self.reveal(c, r, objs & ~sb, rev)
            if depth == 1:
                if g0 > best[0]:
                    for dc, db in dsts:
                        if dc != c:
                            best = (g0, 1, ((sb, db),))
                            break
                continue
            for dc, db in dsts:
                g, nrev = (0, rev) if dc == c else (g0, rev0)
                sub_g, sub_len, sub_moves = self.solve(objs ^ sb ^ db, nrev, depth - 1)
                total = g + sub_g
                if total == 0:
                    continue
                length = 1 + sub_len
                if total > best[0] or (total == best[0] and length < best[1]):
                    best = (total, length, ((sb, db), *sub_moves))
            if best[0] == upper and best[1] == 1:
                break  # nothing can beat revealing everything in one move
        self.memo[key] = best
        return best

    def end_gain(self, objs: int) -> int:
        """Unknown cells the camera sees with the objects at ``objs`` (one look at the end
        of a plan): those before the first object of each column, as the gain model
        lets the view through unknown cells."""
        gain = 0
        known = self.known
        for bits in self.colbits:
            for b in bits:
                if objs & b:
                    break
                if known & b:
                    continue
                gain += 1
                if self.guaranteed:
                    break
        return gain

    def best(self, depth: int) -> tuple[int, int, tuple[tuple[int, int], ...]]:
        """Best plan of the configured reading from the current knowledge."""
        if self.reading.default_search:
            return self.solve(self.k.occupied, 0, depth)
        return self.solve_general(self.k.occupied, 0, depth, 0)

    def solve_general(self, objs: int, rev: int, depth: int, last: int,
                      ) -> tuple[int, int, tuple[tuple[int, int], ...]]:
        """Best ``(gain, length, moves)`` under any :class:`Reading`: gain counted per move
        or at the end, plans of at most or of exactly ``depth`` moves, ``last`` = cell
        of the previous move's object (no_repeat)."""
        rd = self.reading
        at_end = rd.observe == "after_plan"
        exact = rd.plan_length == "exact"
        key = (objs, 0 if at_end else rev, depth, last if rd.no_repeat else 0)
        hit = self.general_memo.get(key)
        if hit is not None:
            return hit
        self.states += 1
        stay = (self.end_gain(objs) if at_end else 0, 0, ())
        best: tuple[int, int, tuple[tuple[int, int], ...]] | None = None if exact else stay
        srcs, dsts = self.expand(objs)
        for c, r, sb in srcs:
            if rd.no_repeat and sb == last:
                continue
            g0, rev0 = (0, rev) if at_end else self.reveal(c, r, objs & ~sb, rev)
            for dc, db in dsts:
                g, nrev = (0, rev) if at_end or dc == c else (g0, rev0)
                child = objs ^ sb ^ db
                if depth == 1:
                    sub: tuple[int, int, tuple[tuple[int, int], ...]] = (
                        self.end_gain(child) if at_end else 0, 0, ())
                else:
                    sub = self.solve_general(child, nrev, depth - 1, db)
                total, length = g + sub[0], 1 + sub[1]
                # Ties: the shortest plan, or (exact) the longest one -- H moves when
                # any sequence of H is possible, not one that strands the last object.
                if (best is None or total > best[0]
                        or (total == best[0] and (length > best[1] if exact
                                                  else length < best[1]))):
                    best = (total, length, ((sb, db), *sub[2]))
        if best is None:  # no move at all: the plan ends here
            best = stay
        self.general_memo[key] = best
        return best

    def has_move(self, objs: int) -> bool:
        srcs, dsts = self.expand(objs)
        return bool(srcs) and bool(dsts)

    def cell(self, b: int) -> Cell:
        i = b.bit_length() - 1
        return divmod(i, self.k.cols)

    def moves_of(self, bits: Sequence[tuple[int, int]]) -> tuple[Move, ...]:
        return tuple((self.cell(s), self.cell(d)) for s, d in bits)

    def min_informative_horizon(self, limit: int) -> int | None:
        """Fewest moves of any plan with gain (breadth-first over gain-free moves)."""
        at_end = self.reading.observe == "after_plan"
        no_repeat = self.reading.no_repeat
        start = (self.k.occupied, 0)
        seen = {start}
        frontier = [start]
        for depth in range(1, limit + 1):
            nxt: list[tuple[int, int]] = []
            for objs, last in frontier:
                srcs, dsts = self.expand(objs)
                for c, r, sb in srcs:
                    if no_repeat and sb == last:
                        continue
                    g0 = 0 if at_end else self.reveal(c, r, objs & ~sb, 0)[0]
                    for dc, db in dsts:
                        child = objs ^ sb ^ db
                        if (self.end_gain(child) > 0) if at_end else (g0 > 0 and dc != c):
                            return depth
                        state = (child, db if no_repeat else 0)
                        if state not in seen:
                            seen.add(state)
                            nxt.append(state)
            if not nxt:
                return None
            frontier = nxt
        return None


def valid_moves(k: Knowledge) -> list[Move]:
    """Every valid single move on the current knowledge, in enumeration order."""
    s = _Search(k)
    srcs, dsts = s.expand(k.occupied)
    return [(s.cell(sb), s.cell(db)) for _, _, sb in srcs for _, db in dsts]


def simulate(k: Knowledge, moves: Sequence[Move], model: str = "optimistic",
             reading: Reading = DEFAULT_READING) -> int:
    """Simulated information gain of ``moves`` (per move, or at the end with
    ``observe: after_plan``); raises ValueError on an invalid move."""
    s = _Search(k, model, reading)
    objs, rev, gain = k.occupied, 0, 0
    for src, dst in moves:
        sb, db = k.bit(src), k.bit(dst)
        srcs, dsts = s.expand(objs)
        col = next((c for c, _, b in srcs if b == sb), None)
        row = next((r for _, r, b in srcs if b == sb), None)
        dcol = next((c for c, b in dsts if b == db), None)
        if col is None or row is None or dcol is None:
            raise ValueError(f"invalid move {src} -> {dst}")
        if dcol != col:
            g, rev = s.reveal(col, row, objs & ~sb, rev)
            gain += g
        objs ^= sb ^ db
    return s.end_gain(objs) if reading.observe == "after_plan" else gain


def best_plan(k: Knowledge, horizon: int, model: str = "optimistic",
              reading: Reading = DEFAULT_READING) -> PlanResult:
    """The sequence of at most (``plan_length: exact``: exactly) ``horizon`` moves with
    the most gain; the shortest such by default (exact search)."""
    if horizon < 1:
        raise ValueError(f"horizon must be at least 1, got {horizon}")
    t0 = time.perf_counter()
    s = _Search(k, model, reading)
    gain, _, bits = s.best(horizon)
    return PlanResult(s.moves_of(bits), gain, horizon, states=s.states,
                      seconds=time.perf_counter() - t0, horizons_tried=(horizon,))


def min_informative_horizon(k: Knowledge, limit: int, model: str = "optimistic",
                            reading: Reading = DEFAULT_READING) -> int | None:
    """Fewest moves of any plan with gain, or None when no plan within ``limit`` has any."""
    return _Search(k, model, reading).min_informative_horizon(limit)


def plan_at_horizon(k: Knowledge, horizon: int, model: str = "optimistic",
                    max_horizon: int | None = None,
                    reading: Reading = DEFAULT_READING) -> PlanResult:
    """One planning step of Algorithm 1 at one horizon (the tree's ``plan_exploration``).

    When the best plan has no gain, ``exhausted`` says whether a longer horizon
    (up to ``max_horizon``, default rows * cols) could still find one.
    """
    result = best_plan(k, horizon, model, reading)
    if result.gain > 0:
        return result
    limit = max_horizon if max_horizon is not None else k.rows * k.cols
    t0 = time.perf_counter()
    h = min_informative_horizon(k, limit, model, reading) if horizon < limit else None
    exhausted = h is None
    return PlanResult((), 0, horizon, exhausted=exhausted, states=result.states,
                      seconds=result.seconds + time.perf_counter() - t0,
                      horizons_tried=(horizon,))


def plan_adaptive(k: Knowledge, h0: int, model: str = "optimistic",
                  max_horizon: int | None = None,
                  reading: Reading = DEFAULT_READING) -> PlanResult:
    """Algorithm 1, lines 9-15: plan at ``h0``, increase the horizon while the gain is 0."""
    h = h0
    tried: list[int] = []
    states = 0
    seconds = 0.0
    while True:
        r = plan_at_horizon(k, h, model, max_horizon, reading)
        tried.append(h)
        states += r.states
        seconds += r.seconds
        if r.gain > 0 or r.exhausted:
            return PlanResult(r.moves, r.gain, h, r.exhausted, states, seconds, tuple(tried))
        h += 1


def plan_fixed(k: Knowledge, horizon: int = 1, model: str = "optimistic",
               reading: Reading = DEFAULT_READING) -> PlanResult:
    """Fixed-horizon baseline: never increases the horizon; zero gain means stop."""
    r = best_plan(k, horizon, model, reading)
    return PlanResult(r.moves, r.gain, horizon, exhausted=r.gain == 0, states=r.states,
                      seconds=r.seconds, horizons_tried=(horizon,))


def plan_random(k: Knowledge, horizon: int, rng: np.random.Generator,
                model: str = "optimistic", reading: Reading = DEFAULT_READING) -> PlanResult:
    """Random baseline: ``horizon`` moves drawn uniformly among the valid ones, step by step.

    With ``random_rule: lively`` (default) moves after which no move at all would
    be possible are skipped when others exist, so the baseline keeps going until
    the grid is explored; ``uniform`` is the thesis' rule and may get stuck.
    """
    t0 = time.perf_counter()
    s = _Search(k, model, reading)
    objs, rev, gain = k.occupied, 0, 0
    chosen: list[tuple[int, int]] = []
    for _ in range(horizon):
        srcs, dsts = s.expand(objs)
        options = [(c, r, sb, dc, db) for c, r, sb in srcs for dc, db in dsts]
        if not options:
            break
        # A move forward within its own column can leave no move at all (the
        # only dead end of the grid); the baseline does not paint itself into it.
        if reading.random_rule == "lively":
            lively = [o for o in options if o[3] != o[0] or s.has_move(objs ^ o[2] ^ o[4])]
            options = lively or options
        c, r, sb, dc, db = options[int(rng.integers(len(options)))]
        if dc != c:
            g, rev = s.reveal(c, r, objs & ~sb, rev)
            gain += g
        objs ^= sb ^ db
        chosen.append((sb, db))
    if reading.observe == "after_plan":
        gain = s.end_gain(objs)
    return PlanResult(s.moves_of(chosen), gain, horizon, exhausted=not chosen,
                      seconds=time.perf_counter() - t0, horizons_tried=(horizon,))


def plan(planner: str, k: Knowledge, horizon: int, rng: np.random.Generator | None = None,
         model: str = "optimistic", max_horizon: int | None = None,
         reading: Reading = DEFAULT_READING) -> PlanResult:
    """One planning step for the tree: the named planner at the current horizon.

    ``adaptive``: :func:`plan_at_horizon` (the tree raises the horizon on zero
    gain); ``fixed``: zero gain is final (``exhausted``); ``random``: any valid
    sequence (``exhausted`` only when no move exists).
    """
    if planner == "adaptive":
        return plan_at_horizon(k, horizon, model, max_horizon, reading)
    if planner == "fixed":
        return plan_fixed(k, horizon, model, reading)
    if planner == "random":
        if rng is None:
            raise ValueError("the random planner needs a numpy Generator")
        return plan_random(k, horizon, rng, model, reading)
    raise ValueError(f"planner must be one of {PLANNERS}, got {planner!r}")
