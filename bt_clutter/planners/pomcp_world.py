"""The contextual grid as a POMDP generative model, in plain tuples (the POMCP planner's simulator).

POMCP simulates tens of thousands of steps per decision, so this model keeps a
world in a few tuples and ints rather than a
:class:`~bt_clutter.beliefs.search_state.SearchState`. A :class:`Sim` is one
particle's full world: the original contents ``x`` of every cell (the MRF
sample), the target's cell, and the robot's situation (what is where now, what it
has seen and categorized, what it holds). Objects are named by their original
cell (their MRF variable, ``SearchObject.origin``), so a move the robot refused
(``SearchState.refused``) maps to ``(kind, object, src, dst)`` here too.

The actions and observations are the contextual planners' (planners/contextual.py):

* ``categorize`` one visible uncategorized object, or all of them at once
  (contextual-MC's first action): observes their categories ``x``;
* a visible object's *move out* of its column, chosen by the planners' rule
  (:func:`~bt_clutter.planners.contextual.move_out` with the move-only
  destination cost: a cell whose column hides nothing unknown, else ``remove``,
  else the column hiding the fewest unknown cells); refused moves are left out;
* ``replace`` the held object on the destination of the same rule;
* observes, for a move, each revealed cell along the emptied column in turn:
  free, an object, or the target (which ends the search).

Rewards: -1 per move (the experiments count moves), ``-categorize_cost`` per
categorize action, 0 once the target is seen.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from functools import cached_property

CATEGORIZE, CATEGORIZE_ALL, RELOCATE, REMOVE, REPLACE, STOP = range(6)
KIND_NAMES = ("categorize", "categorize", "relocate", "remove", "replace", "stop")
FREE_SEEN, OBJECT_SEEN, TARGET_SEEN = 0, 1, 2
Act = tuple[int, int, int]  # (kind, a, b): categorize (cell, -1), relocate (src, dst), ...
Refusal = tuple[int, int, int, int]  # (kind, object, src, dst); -1 for the gripper


@dataclass(frozen=True)
class Grid:
    """The static part of the model: the grid's shape, the target category, the prices."""

    rows: int
    cols: int
    target_category: int
    categorize_cost: float = 0.1
    refused: frozenset[Refusal] = frozenset()
    # cells an object may be put into (None: all; the shelf: the rows the hand reaches)
    placeable: frozenset[int] | None = None

    @cached_property
    def columns(self) -> tuple[tuple[int, ...], ...]:
        return tuple(tuple(r * self.cols + c for r in range(self.rows)) for c in range(self.cols))

    @cached_property
    def behind(self) -> tuple[tuple[int, ...], ...]:
        """Cells behind each cell in its column, front to back."""
        return tuple(tuple(k * self.cols + i % self.cols for k in range(i // self.cols + 1,
                                                                         self.rows))
                     for i in range(self.rows * self.cols))


@dataclass(frozen=True, slots=True)
class Sim:
    """One world: the hidden contents and the robot's situation in it."""

    at: tuple[int, ...]  # per cell: the object now there (its origin cell), -1 empty
    held: int  # the object in the second gripper, -1 none
    known: int  # bitmask of the cells seen so far (their original content is known)
    cats: int  # bitmask of the categorized objects
    x: tuple[int, ...]  # original content of every cell: 0 free, else a category state
    target: int  # the target's origin cell
    found: bool = False

    def key(self) -> tuple[object, ...]:
        return (self.at, self.held, self.known, self.cats, self.target, self.found)


def visible(g: Grid, s: Sim) -> tuple[list[int], list[int]]:
    """``(objects, free cells)`` nothing stands in front of."""
    objs: list[int] = []
    free: list[int] = []
    at = s.at
    for col in g.columns:
        for i in col:
            if at[i] >= 0:
                objs.append(i)
                break
            free.append(i)
    return objs, free


def unknown_behind(g: Grid, s: Sim, cell: int) -> int:
    """Unknown cells the view would reach if ``cell`` were emptied (move-only's gain)."""
    n = 0
    for i in g.behind[cell]:
        if (s.known >> i) & 1:
            if s.at[i] >= 0:
                break
        else:
            n += 1
    return n


def column_unknown(g: Grid, s: Sim) -> list[int]:
    """Unknown cells per column (what a destination in that column hides)."""
    return [sum(1 for i in col if not (s.known >> i) & 1) for col in g.columns]


def _allowed(g: Grid, kind: int, obj: int, src: int, dst: int) -> bool:
    return not g.refused or (kind, obj, src, dst) not in g.refused


def _destination(g: Grid, free: list[int], unknown: list[int], col: int, obj: int, src: int,
                 kind: int) -> int | None:
    """The rule's destination: fewest unknown cells in its column, then deepest, then index."""
    best: tuple[int, int, int] | None = None
    cols = g.cols
    for d in free:
        if d % cols == col or not _allowed(g, kind, obj, src, d) or (
                g.placeable is not None and d not in g.placeable):
            continue
        k = (unknown[d % cols], -(d // cols), d)
        if best is None or k < best:
            best = k
    return None if best is None else best[2]


def move_out(g: Grid, s: Sim, src: int, free: list[int], unknown: list[int]) -> Act | None:
    """The planners' move of the object at ``src`` out of its column (refusals left out)."""
    obj = s.at[src]
    d = _destination(g, free, unknown, src % g.cols, obj, src, RELOCATE)
    if d is not None and unknown[d % g.cols] == 0:
        return (RELOCATE, src, d)
    if s.held < 0 and _allowed(g, REMOVE, obj, src, -1):
        return (REMOVE, src, -1)
    return None if d is None else (RELOCATE, src, d)


def actions(g: Grid, s: Sim) -> list[Act]:
    """The valid actions: categorize each (or every) visible uncategorized object, move each
    visible object out, replace the held object. Depends only on what the robot knows."""
    if s.found:
        return [(STOP, -1, -1)]
    objs, free = visible(g, s)
    out: list[Act] = []
    uncategorized = [i for i in objs if not (s.cats >> s.at[i]) & 1]
    out += [(CATEGORIZE, i, -1) for i in uncategorized]
    if len(uncategorized) > 1:
        out.append((CATEGORIZE_ALL, -1, -1))
    unknown = column_unknown(g, s)
    for i in objs:
        a = move_out(g, s, i, free, unknown)
        if a is not None:
            out.append(a)
    if s.held >= 0:
        d = _destination(g, free, unknown, -1, s.held, -1, REPLACE)
        if d is not None:
            out.append((REPLACE, d, -1))
    return out or [(STOP, -1, -1)]


def uncategorized_visible(g: Grid, s: Sim) -> list[int]:
    return [i for i in visible(g, s)[0] if not (s.cats >> s.at[i]) & 1]


def step(g: Grid, s: Sim, a: Act) -> tuple[Sim, tuple[int, ...], float]:
    """``(next world, observation, reward)`` of action ``a``."""
    kind = a[0]
    if kind == STOP:
        return s, (), 0.0 if s.found else -1.0
    if kind in (CATEGORIZE, CATEGORIZE_ALL):
        cells = [a[1]] if kind == CATEGORIZE else uncategorized_visible(g, s)
        objs = [s.at[i] for i in cells]
        cats = s.cats
        for o in objs:
            cats |= 1 << o
        nxt = Sim(s.at, s.held, s.known, cats, s.x, s.target, s.found)
        return nxt, tuple(s.x[o] for o in objs), -g.categorize_cost
    at = list(s.at)
    held = s.held
    if kind == REPLACE:
        at[a[1]] = held
        return Sim(tuple(at), -1, s.known, s.cats, s.x, s.target, s.found), (), -1.0
    src = a[1]
    obj = at[src]
    at[src] = -1
    if kind == RELOCATE:
        at[a[2]] = obj
    else:
        held = obj
    known = s.known
    found = s.found
    seen: list[int] = []
    for i in g.behind[src]:
        if (known >> i) & 1:
            if at[i] >= 0:
                break
            continue
        known |= 1 << i
        o = at[i]
        if o < 0:
            seen.append(FREE_SEEN)
            continue
        if o == s.target:
            found = True
            seen.append(TARGET_SEEN)
        else:
            seen.append(OBJECT_SEEN)
        break
    return Sim(tuple(at), held, known, s.cats, s.x, s.target, found), tuple(seen), -1.0


def rollout_moves(g: Grid, s: Sim, valid: list[Act]) -> list[Act]:
    """The rollout policy's choices among ``valid``: move-only's (the moves revealing the
    most unknown cells; every move when none reveals anything). Never categorizes."""
    moves = [a for a in valid if a[0] in (RELOCATE, REMOVE, REPLACE)]
    if not moves:
        return [(STOP, -1, -1)]
    scored = [(unknown_behind(g, s, a[1]) if a[0] != REPLACE else 0, a) for a in moves]
    top = max(v for v, _ in scored)
    return [a for v, a in scored if v == top]


def rollout_action(g: Grid, s: Sim, rng: random.Random) -> Act:
    """One rollout step: a uniform choice among :func:`rollout_moves`."""
    ties = rollout_moves(g, s, actions(g, s))
    return ties[rng.randrange(len(ties))] if len(ties) > 1 else ties[0]
