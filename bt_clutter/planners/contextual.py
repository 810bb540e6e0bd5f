"""Contextual object search (thesis chapter 4, Algorithm 2): gains and four planners, pure.

Actions on a :class:`~bt_clutter.beliefs.search_state.SearchState`:
``categorize`` a visible object of unknown category, ``relocate`` a visible
object to a visible free cell, ``remove`` it into the second gripper (at most
one held), ``replace`` the held object on a visible free cell.

**Gain** (eq. 4.5) is the expected reduction of the target-location entropy
``H(Y)`` over an action's next states, each scored by conditioning the belief
and re-running loopy BP (:class:`~bt_clutter.planners.contextual_gains.GainModel`,
which runs a decision's solves together):

* categorize (4.4.1): the N_c categories of the object's original cell ``w``,
  with probabilities from the current marginals (first level of inference);
  for each, the belief given ``X_w = q`` (second level) and its ``H(Y | q)``;
* relocate / remove (4.4.2): the object leaves its column, revealing the unknown
  cells behind it one by one (:meth:`SearchState.reveal_order`): the next
  states are "the first k - 1 free, the k-th occupied" for each k, and "all
  free". Their probabilities are chained as in eq. 4.7, in reveal order:
  ``P(f_1 free) P(f_2 free | f_1 free) ... P(f_k occupied | f_1..f_{k-1} free)``,
  one conditioned solve per prefix. (Eq. 4.7 conditions on the occupied cell
  first; under exact inference both orders give the same probability. In
  reveal order the outcome probabilities sum to exactly 1 under LBP too, and
  the prefixes are shared by all outcomes.) Revealed cells leave ``U``, so a
  move's gain can be negative (revealing the likeliest cell as occupied
  spreads ``P_Y`` over the rest). With ``target_outcome`` an occupied revealed
  cell also has the outcome "it is the target" (probability ``P_Y`` of that
  cell, entropy 0, the search ends) — the thesis leaves that outcome out; it
  is an option, off by default;
* replace: zero gain.

**Planners** (thesis 4.5):

* ``random``: a uniformly random valid move (relocate anywhere, remove, replace);
* ``move-only``: gain = the number of unknown cells behind the moved object;
  ties broken at random;
* ``contextual-sc`` (Algorithm 2, thesis 4.5's "categorization of at most one of
  the visible objects" read as **one categorization per search**): the first
  action categorizes the object of largest categorization gain; then, when some
  cell's ``P_Y`` exceeds ``threshold``, the fewest moves that reveal it; else the
  move of largest positive gain. This reading is the default SC because it is
  the one the thesis' results point to (Table 4.1: MC better than SC at every
  depth; the thesis also reports "an average of just one categorization");
* ``contextual-sc-per-action``: the other reading, **one object per categorize
  action**, with no limit per search: after the first categorization the gain
  branch weighs one categorization (the best object) against every move, at
  every step;
* ``contextual-mc``: as SC per action, but the first action categorizes every
  visible object.

``max_categorized`` > 0 overrides a planner's limit: no categorization once
that many objects are categorized.

**Categorization cost.** In the gain branch a categorize candidate scores its
gain minus ``categorize_cost`` (nats of H(Y); the task node sets it to a price
of time times the categorizer's expected answer time). The thesis compares
gains alone: ``categorize_cost = 0``, the default. Moves are not charged: they
are what the experiments count.

**Horizon** (Algorithm 2 lines 21-23): at horizon ``h`` a plan is up to
``h - 1`` moves that reveal nothing (replace the held object, move an object
with nothing unknown behind it) followed by one informative action — the
contextual counterpart of Algorithm 1's horizon. A plan's gain is its last
action's. When no plan has positive gain the caller raises the horizon; past
``max_horizon`` the decision is ``exhausted`` and the contextual planners fall
back to revealing the likeliest cell (the thesis' loop would not end when every
gain is negative). Only a plan's first action is executed; the search then
observes and plans again from horizon 1.

Relocation destinations are not part of the gain; the planners put an object
where it hides no unknown cell (a column whose unknown cells are all seen),
deepest cell first, else remove it if the gripper is free, else the column
hiding the least ``P_Y`` mass (move-only: the fewest unknown cells).

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.beliefs.contextual import ContextualBelief
    >>> from bt_clutter.beliefs.search_state import SearchState
    >>> s = SearchState.empty(2, 2, target_category=1).observed(
    ...     free=[(0, 1), (1, 1)], objects={(0, 0): "obj0"})
    >>> b = ContextualBelief.create(s, ContextModel.build(["A", "B"]))
    >>> d = decide(b, "move-only", rng=np.random.default_rng(0))
    >>> d.action.kind, d.action.cells, d.gain
    ('relocate', (0, 3), 1.0)
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.search_state import (
    OCCUPIED,
    TAKE,
    UNKNOWN,
    MoveKey,
    SearchState,
)
from bt_clutter.planners.contextual_gains import GainModel

PLANNERS: tuple[str, ...] = ("random", "move-only", "contextual-sc", "contextual-sc-per-action",
                             "contextual-mc", "pomcp")  # pomcp: planners/pomcp.py
CONTEXTUAL: tuple[str, ...] = ("contextual-sc", "contextual-sc-per-action", "contextual-mc")
# Objects a planner categorizes per search (0: no limit); ``max_categorized`` overrides.
CATEGORIZE_LIMIT: dict[str, int] = {"contextual-sc": 1}
KINDS: tuple[str, ...] = ("categorize", "relocate", "remove", "replace")
DEFAULT_THRESHOLD = 0.5
DEFAULT_MAX_HORIZON = 8
MIN_GAIN = 1e-9  # gains below this count as zero (floating-point noise of LBP)


@dataclass(frozen=True)
class Action:
    """One action; ``cells`` are cell indices.

    categorize: the object cells (one, or all visible for contextual-MC);
    relocate: ``(src, dst)``; remove: ``(src,)``; replace: ``(dst,)``."""

    kind: str
    cells: tuple[int, ...]
    gain: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"action kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def is_move(self) -> bool:
        return self.kind != "categorize"

    def target(self, state: SearchState) -> Any:
        """The primitive target, as grid cells ``[row, col]`` (blackboard-friendly)."""
        cells = [list(state.cell(i)) for i in self.cells]
        if self.kind == "categorize":
            return cells
        if self.kind == "relocate":
            return cells
        return cells[0]

    def describe(self, state: SearchState) -> str:
        cells = " -> ".join(str(list(state.cell(i))) for i in self.cells)
        return f"{self.kind} {cells}"


@dataclass(frozen=True)
class Decision:
    """What a planner chose, why, and what it weighed."""

    actions: tuple[Action, ...]  # the plan; only the first is executed
    gain: float
    horizon: int
    branch: str  # first | threshold | gain | fallback | random | none
    exhausted: bool = False  # no plan with positive gain at any horizon up to max
    alternatives: tuple[Action, ...] = ()  # best candidates by gain (of those weighed to
    # the end: the gain branch prunes moves that cannot win), chosen one first
    seconds: float = 0.0
    solves: int = 0  # LBP solves this decision ran
    fallbacks: int = 0  # of those, solves whose LBP did not converge (damped retry or Gibbs)

    @property
    def action(self) -> Action | None:
        return self.actions[0] if self.actions else None


# --- gains: GainModel (contextual_gains.py, eq. 4.5, batched solves) ----------------
# --- moves -------------------------------------------------------------------------


class Done(Protocol):
    """How a decision is made final (``decide_adaptive``'s closure)."""

    def __call__(self, actions: Sequence[Action], gain: float, name: str,
                 alts: Sequence[Action] = (), exhausted: bool = False) -> Decision: ...

def _column(state: SearchState, i: int) -> int:
    return i % state.cols


def destination_cost(state: SearchState, dst: int, p_y: np.ndarray | None) -> float:
    """What putting an object on ``dst`` hides: P_Y mass (or count) of its column's unknowns."""
    col = state.column(_column(state, dst))
    unknown = [i for i in col if state.status[i] == UNKNOWN]
    if p_y is None:
        return float(len(unknown))
    return float(sum(p_y[i] for i in unknown)) + 1e-6 * len(unknown)


def move_out(state: SearchState, src: int, p_y: np.ndarray | None) -> Action | None:
    """The move that takes the object at ``src`` out of its column, or None.

    Relocate to a visible free cell of another column that hides nothing unknown
    (deepest first); else remove when the gripper is free; else relocate where it
    hides the least. Moves the robot refused before (:meth:`SearchState.allows`) are
    left out."""
    col = _column(state, src)
    dsts = [d for d in state.destinations()
            if _column(state, d) != col and state.allows("relocate", (src, d))]
    ranked = sorted(dsts, key=lambda d: (destination_cost(state, d, p_y), -d // state.cols, d))
    if ranked and destination_cost(state, ranked[0], p_y) == 0.0:
        return Action("relocate", (src, ranked[0]))
    if state.held is None and state.allows("remove", (src,)):
        return Action("remove", (src,))
    if ranked:
        return Action("relocate", (src, ranked[0]))
    return None


def apply(state: SearchState, action: Action) -> SearchState:
    """The state after a move, before observing (nothing revealed). An object the robot
    could not take (a ``TAKE`` refusal) may be taken once an object that was in its way
    has moved, as the robot's own memory has it, or after any move when its refusal named
    nothing in the way."""
    if action.kind == "relocate":
        after = state.relocated(*action.cells)
    elif action.kind == "remove":
        after = state.removed(action.cells[0])
    elif action.kind == "replace":
        after = state.replaced(action.cells[0])
    else:
        return state
    if any(k[0] == TAKE for k in after.refused):
        moved = action.cells[0] if action.kind in ("relocate", "remove") else -1
        lifted = {(k[1], k[2]) for k in after.refused
                  if k[0] == TAKE and (k[3] < 0 or k[3] == moved)}
        if lifted:
            after = replace(after, refused=frozenset(
                k for k in after.refused if k[0] != TAKE or (k[1], k[2]) not in lifted))
    return after


def valid_moves(state: SearchState) -> list[Action]:
    """Every valid move: relocate any visible object to any visible free cell, remove
    (gripper free), replace (object held)."""
    free = state.destinations()
    out = [Action("relocate", (s, d)) for s in state.visible_objects() for d in free]
    if state.held is None:
        out += [Action("remove", (s,)) for s in state.visible_objects()]
    else:
        out += [Action("replace", (d,)) for d in free]
    return [a for a in out if state.allows(a.kind, a.cells)]


def prep_moves(state: SearchState) -> list[Action]:
    """Moves that reveal nothing but may make an informative move possible."""
    out = [Action("replace", (d,)) for d in state.destinations()] if state.held else []
    for s in state.visible_objects():
        if state.reveal_order(s):
            continue
        out += [Action("relocate", (s, d)) for d in state.destinations()
                if _column(state, d) != _column(state, s)]
        if state.held is None:
            out.append(Action("remove", (s,)))
    return [a for a in out if state.allows(a.kind, a.cells)]


def informative_moves(state: SearchState, p_y: np.ndarray | None) -> list[tuple[Action, list[int]]]:
    """For each visible object with unknown cells behind it: its move out and what it reveals."""
    out = []
    for s in state.visible_objects():
        order = state.reveal_order(s)
        if not order:
            continue
        a = move_out(state, s, p_y)
        if a is not None:
            out.append((a, order))
    return out


def _state_key(state: SearchState) -> tuple[bytes, str | None]:
    return state.status.tobytes(), state.held


def plans_at_horizon(state: SearchState, horizon: int, p_y: np.ndarray | None
                     ) -> list[tuple[tuple[Action, ...], list[int]]]:
    """Plans of at most ``horizon`` moves ending in an informative move, shortest first
    (``(moves, reveal order of the last move)``), one per distinct reveal."""
    if horizon < 1:
        raise ValueError(f"horizon must be at least 1, got {horizon}")
    found: dict[tuple[int, ...], tuple[tuple[Action, ...], list[int]]] = {}
    frontier: list[tuple[SearchState, tuple[Action, ...]]] = [(state, ())]
    seen = {_state_key(state)}
    for depth in range(horizon):
        nxt: list[tuple[SearchState, tuple[Action, ...]]] = []
        for s, prefix in frontier:
            for a, order in informative_moves(s, p_y):
                found.setdefault(tuple(order), ((*prefix, a), order))
            if depth + 1 < horizon:
                for a in prep_moves(s):
                    child = apply(s, a)
                    key = _state_key(child)
                    if key not in seen:
                        seen.add(key)
                        nxt.append((child, (*prefix, a)))
        frontier = nxt
        if not frontier:
            break
    return list(found.values())


def reveal_plan(state: SearchState, cell: int, p_y: np.ndarray | None) -> tuple[Action, ...] | None:
    """The fewest moves that make the unseen ``cell`` visible (unknown cells in
    front of it assumed free), or None when impossible."""
    if state.status[cell] != UNKNOWN:
        return None
    r, c = divmod(cell, state.cols)
    s = state
    moves: list[Action] = []
    for k in range(r):
        i = k * state.cols + c
        if s.status[i] != OCCUPIED:
            continue
        a = move_out(s, i, p_y)
        if a is None:
            return None
        moves.append(a)
        s = apply(s, a)
    return tuple(moves) if moves else None


# --- planners --------------------------------------------------------------------


def _with_gain(moves: tuple[Action, ...], gain: float) -> tuple[Action, ...]:
    last = moves[-1]
    return (*moves[:-1], Action(last.kind, last.cells, gain))


def _categorize_candidates(gains: GainModel, cells: Sequence[int], cost: float = 0.0
                           ) -> list[tuple[tuple[Action, ...], float]]:
    """One categorize action per cell, scored by its gain minus ``cost``."""
    out: list[tuple[tuple[Action, ...], float]] = []
    for c in cells:
        g = gains.categorize_gain(c) - cost
        out.append(((Action("categorize", (c,), g),), g))
    return out


def categorize_limit(planner: str, max_categorized: int = 0) -> int:
    """Objects ``planner`` may categorize per search (0: no limit)."""
    return max_categorized if max_categorized > 0 else CATEGORIZE_LIMIT.get(planner, 0)


def _ranked(cands: list[tuple[tuple[Action, ...], float]], k: int = 4) -> tuple[Action, ...]:
    order = sorted(range(len(cands)), key=lambda j: -cands[j][1])
    return tuple(cands[j][0][-1] for j in order[:k])


BRANCHES: tuple[str, ...] = ("first", "threshold", "gain", "fallback")


def plan_branch(belief: ContextualBelief, planner: str, branch: str, *, horizon: int = 1,
                rng: np.random.Generator | None = None, threshold: float = DEFAULT_THRESHOLD,
                max_horizon: int = DEFAULT_MAX_HORIZON, target_outcome: bool = False,
                max_categorized: int = 0, categorize_cost: float = 0.0,
                refused: frozenset[MoveKey] = frozenset(),
                pomcp: dict[str, Any] | None = None, prune: bool = True) -> Decision:
    """One branch of Algorithm 2's decision (the tree's ``plan_search`` node).

    ``first``: contextual planners' forced first categorization (before anything
    is categorized); ``threshold``: the fewest moves revealing the cell whose
    P_Y exceeds ``threshold`` (contextual planners); ``gain``: the action of
    largest positive gain at ``horizon`` (every planner; random: a random move);
    ``fallback``: reveal the likeliest cell when no horizon helps (contextual).
    ``max_categorized`` > 0 stops categorizing once that many objects are
    categorized (default: the planner's own limit, :func:`categorize_limit`);
    ``categorize_cost`` is subtracted from categorize gains in the gain branch;
    ``refused`` moves (:meth:`SearchState.move_key`) are never proposed.
    ``prune``: the gain branch stops weighing moves that cannot win (the same decision
    and gain, fewer solves; :mod:`~bt_clutter.planners.contextual_gains`).
    ``pomcp``: the POMCP peer's settings (:class:`~bt_clutter.planners.pomcp.PomcpSettings`;
    it plans in the gain branch only). A decision without actions means the branch does not apply or found nothing."""
    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {PLANNERS}, got {planner!r}")
    if branch not in BRANCHES:
        raise ValueError(f"branch must be one of {BRANCHES}, got {branch!r}")
    t0 = time.perf_counter()
    solves0 = belief.solver.stats.solves
    fallbacks0 = belief.solver.stats.nonconverged
    state = belief.state
    if refused:
        state = replace(state, refused=state.refused | refused)

    def done(actions: Sequence[Action], gain: float, name: str, alts: Sequence[Action] = (),
             exhausted: bool = False) -> Decision:
        return Decision(tuple(actions), float(gain), horizon, name, exhausted, tuple(alts),
                        time.perf_counter() - t0, belief.solver.stats.solves - solves0,
                        belief.solver.stats.nonconverged - fallbacks0)

    if planner not in CONTEXTUAL:
        if branch != "gain":
            return done((), 0.0, "none", exhausted=branch == "fallback")
        if rng is None:
            raise ValueError(f"the {planner} planner needs a numpy Generator")
        if planner == "pomcp":
            from bt_clutter.planners.pomcp import decide_pomcp, settings_from

            return decide_pomcp(belief, rng, settings_from(pomcp), state.refused)
        if planner == "random":
            return _random_move(state, rng, done)
        cands = [(_with_gain(moves, float(len(order))), float(len(order)))
                 for moves, order in plans_at_horizon(state, horizon, None)]
        if not cands:
            return done((), 0.0, "none")
        top = max(g for _, g in cands)
        ties = [c for c in cands if c[1] == top]
        shortest = min(len(m) for m, _ in ties)
        ties = [c for c in ties if len(c[0]) == shortest]
        chosen = ties[int(rng.integers(len(ties)))]
        alts = (chosen[0][-1], *[a for a in _ranked(cands) if a != chosen[0][-1]][:3])
        return done(chosen[0], top, "gain", alts)

    gains = GainModel(belief, target_outcome)
    uncategorized = state.uncategorized_visible()
    if branch == "first":
        first = not any(o.category is not None for o in state.objects.values())
        if not (first and uncategorized):
            return done((), 0.0, "none")
        gains.prefetch(uncategorized)  # every conditioned solve of the decision in one batch
        cands = _categorize_candidates(gains, uncategorized)
        if planner == "contextual-mc":
            total = float(sum(g for _, g in cands))
            return done((Action("categorize", tuple(uncategorized), total),), total, "first",
                        _ranked(cands))
        best = max(cands, key=lambda c: c[1])
        return done(best[0], best[1], "first", _ranked(cands))

    p_y = belief.p_y
    if branch == "threshold":
        if p_y.size and float(p_y.max()) > threshold:
            cell = int(np.argmax(p_y))
            plan = reveal_plan(state, cell, p_y)
            if plan:
                return done(plan, float(p_y[cell]), "threshold")
        return done((), 0.0, "none")

    categorized = sum(o.category is not None for o in state.objects.values())
    limit = categorize_limit(planner, max_categorized)
    if limit and categorized >= limit:
        uncategorized = []
    plans = plans_at_horizon(state, horizon, p_y)
    # the gain branch stops weighing a move once it cannot win (contextual_gains: pruning);
    # the fallback ranks every move
    gains.prefetch(uncategorized, [order for _, order in plans],
                   prune=categorize_cost if prune and branch == "gain" else None)
    cands = _categorize_candidates(gains, uncategorized, categorize_cost)
    for moves, order in plans:
        if gains.pruned(order) is None:
            g = gains.reveal_gain(order)
            cands.append((_with_gain(moves, g), g))
    if branch == "fallback":
        return _fallback(state, belief.p_y, done, cands)
    positive = [c for c in cands if c[1] > MIN_GAIN]
    if positive:
        # largest gain; among equal gains the shorter plan, then categorize first
        best = max(positive, key=lambda c: (c[1], -len(c[0])))
        return done(best[0], best[1], "gain", _ranked(cands))
    return done((), max((g for _, g in cands), default=0.0), "none", _ranked(cands))


def _fallback(state: SearchState, p_y: np.ndarray, done: Done,
              cands: list[tuple[tuple[Action, ...], float]]) -> Decision:
    """No positive gain at any horizon: reveal the likeliest cell, else the best move."""
    for cell in np.argsort(-p_y, kind="stable"):
        if p_y[cell] <= 0:
            break
        plan = reveal_plan(state, int(cell), p_y)
        if plan:
            return done(plan, 0.0, "fallback", _ranked(cands), exhausted=True)
    moves = [c for c in cands if c[0][-1].is_move]
    if moves:
        best = max(moves, key=lambda c: c[1])
        return done(best[0], best[1], "fallback", _ranked(cands), exhausted=True)
    return done((), 0.0, "none", _ranked(cands), exhausted=True)


def _random_move(state: SearchState, rng: np.random.Generator, done: Done) -> Decision:
    """The random baseline, which "randomly selects which object to move and where": an
    object uniformly (the held one included), then a destination uniformly (the
    gripper included). Filling the
    last visible free cell while holding an object leaves no move at all (the grid's
    only dead end); the baseline does not paint itself into it."""
    lively = [a for a in valid_moves(state) if valid_moves(apply(state, a))] \
        or valid_moves(state)
    if not lively:
        return done((), 0.0, "none", exhausted=True)
    by_object: dict[int, list[Action]] = {}
    for a in lively:
        by_object.setdefault(-1 if a.kind == "replace" else a.cells[0], []).append(a)
    objects = sorted(by_object)
    options = by_object[objects[int(rng.integers(len(objects)))]]
    return done((options[int(rng.integers(len(options)))],), 0.0, "random")


def decide(belief: ContextualBelief, planner: str, *, horizon: int = 1,
           rng: np.random.Generator | None = None, threshold: float = DEFAULT_THRESHOLD,
           max_horizon: int = DEFAULT_MAX_HORIZON, target_outcome: bool = False,
           use_threshold: bool = True, max_categorized: int = 0,
           categorize_cost: float = 0.0, refused: frozenset[MoveKey] = frozenset(),
           prune: bool = True) -> Decision:
    """One planning step of ``planner`` at ``horizon``: the branches in the tree's order.

    A decision with no actions and ``exhausted`` False means "no positive gain
    at this horizon: raise it"; ``exhausted`` means no horizon up to
    ``max_horizon`` helps (contextual planners then return their fallback)."""
    kw: dict[str, Any] = {"horizon": horizon, "rng": rng, "threshold": threshold,
                          "max_horizon": max_horizon, "target_outcome": target_outcome,
                          "max_categorized": max_categorized,
                          "categorize_cost": categorize_cost, "refused": refused,
                          "prune": prune}
    seconds, solves, fallbacks = 0.0, 0, 0
    d: Decision | None = None
    branches = ["first", "threshold", "gain"] if use_threshold else ["first", "gain"]
    if horizon >= max_horizon:
        branches.append("fallback")
    for branch in branches:
        d = plan_branch(belief, planner, branch, **kw)
        seconds += d.seconds
        solves += d.solves
        fallbacks += d.fallbacks
        if d.actions:
            break
    assert d is not None
    exhausted = not d.actions and horizon >= max_horizon
    return Decision(d.actions, d.gain, horizon, d.branch, d.exhausted or exhausted,
                    d.alternatives, seconds, solves, fallbacks)


def decide_adaptive(belief: ContextualBelief, planner: str, *, h0: int = 1, **kwargs: Any
                    ) -> Decision:
    """Algorithm 2 lines 15-23: plan at ``h0``, raise the horizon while nothing has gain."""
    h = h0
    seconds = 0.0
    solves = fallbacks = 0
    max_h = int(kwargs.get("max_horizon", DEFAULT_MAX_HORIZON))
    while True:
        d = decide(belief, planner, horizon=h, **kwargs)
        seconds += d.seconds
        solves += d.solves
        fallbacks += d.fallbacks
        if d.actions or d.exhausted or h >= max_h:
            return Decision(d.actions, d.gain, h, d.branch, d.exhausted or not d.actions,
                            d.alternatives, seconds, solves, fallbacks)
        h += 1
