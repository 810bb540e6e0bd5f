"""Eq. 4.5 gains of the contextual planners, with a decision's conditioned solves batched.

The gains are those of :mod:`bt_clutter.planners.contextual` (its docstring
states them). Each gain is written as a generator of *steps*: it yields the
``(evidence, unseen)`` pairs it needs solved next, receives their
:class:`~bt_clutter.cooccurrence.solver.Inference`, and returns its outcomes.
A categorization needs one step (one solve per category); a move needs one
step per revealed cell (that cell occupied, and the next prefix free), since
whether a deeper prefix is needed depends on the shallower one's marginals.
:meth:`GainModel.prefetch` advances every candidate of a decision in lockstep,
so each round is one batched LBP run
(:meth:`~bt_clutter.cooccurrence.solver.Solver.infer_many`) instead of tens of
solo runs. It asks for exactly the evidence sets the one-at-a-time evaluation
asks for, and each result equals the solo one, so gains and decisions are
unchanged (``tests/planners/test_contextual_batched.py``).

**Pruning** (``prefetch(..., prune=cost)``, the gain branch's decision). After
each round a move's gain is known to lie in an interval: the outcomes revealed
so far contribute exactly; the rest have probability ``reach`` (every cell
revealed so far free) and an entropy between 0 and ``log |U'|`` (``U'`` the
unseen cells left), so they add between ``reach (H - log |U'|)`` and
``reach H``. A move whose upper bound is below some candidate's lower bound
cannot be the decision's largest gain, and its deeper prefixes are not
solved. The decision, its gain and every solve it uses are those of the full
evaluation; only the pruned moves' exact gains are unknown
(:meth:`GainModel.pruned`), so the decision's alternatives list the moves
weighed to the end. On 6x8 move decisions this skips about half the solves.
"""

from __future__ import annotations

from collections.abc import Generator, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.solver import Inference

Request = tuple[Evidence, np.ndarray]  # evidence, unseen cells
Steps = Generator[list[Request], list[Inference], list[Any]]
TINY = 1e-12  # outcomes less likely than this are left out
PRUNE_MARGIN = 1e-9  # a bound must miss by more than this (rounding of the sums)
K = TypeVar("K")


@dataclass
class GainModel:
    """Eq. 4.5 gains on one belief, with the conditioned solves shared and cached."""

    belief: ContextualBelief
    target_outcome: bool = False
    _categorized: dict[int, list[tuple[int, float, float]]] = field(default_factory=dict)
    _revealed: dict[tuple[int, ...], list[tuple[str, float, float]]] = field(default_factory=dict)
    _pruned: dict[tuple[int, ...], float] = field(default_factory=dict)
    # per reveal order in progress: (exact part of the gain, reach, unseen cells left)
    _progress: dict[tuple[int, ...], tuple[float, float, int]] = field(default_factory=dict)

    def prefetch(self, cells: Iterable[int] = (), orders: Iterable[Sequence[int]] = (),
                 prune: float | None = None) -> None:
        """Compute the outcomes of categorizing ``cells`` and of revealing ``orders``
        together, one batched solve per round. With ``prune`` (the categorize cost of
        the comparison), stop revealing an order once its gain cannot be the largest
        of these candidates (module docstring); :meth:`pruned` then has its bound."""
        gens: dict[tuple[int, ...], Steps] = {}  # (cell,) or (-1, *order): never equal
        for c in cells:
            if c not in self._categorized:
                gens[(c,)] = self._categorize_steps(c)
        for o in orders:
            if tuple(o) not in self._revealed:
                gens.setdefault((-1, *o), self._reveal_steps(tuple(o)))
        cut = None
        if prune is not None:
            known = [self.categorize_gain(c) - prune for c in cells if c in self._categorized]
            known += [self.reveal_gain(o) for o in orders if tuple(o) in self._revealed]
            cut = _Pruning(self, prune, max(known, default=-np.inf))
        for key, out in _lockstep(self.belief, gens, cut).items():
            if key[0] >= 0:
                self._categorized[key[0]] = out
            else:
                self._revealed[key[1:]] = out

    def pruned(self, order: Sequence[int]) -> float | None:
        """The upper bound of a pruned order's gain (None: not pruned)."""
        return self._pruned.get(tuple(order))

    def bounds(self, order: tuple[int, ...]) -> tuple[float, float]:
        """``(lower, upper)`` bound of an order's reveal gain from the rounds so far."""
        known, reach, left = self._progress[order]
        h = self.belief.entropy
        low = h - float(np.log(left)) if left > 1 else h  # U' of 0 or 1 cells: H = 0
        return known + reach * low, known + reach * h

    def categorize_outcomes(self, cell: int) -> list[tuple[int, float, float]]:
        """``(category state, probability, H(Y | category))`` for the object at ``cell``."""
        if cell not in self._categorized:
            self.prefetch(cells=[cell])
        return self._categorized[cell]

    def categorize_gain(self, cell: int) -> float:
        h = self.belief.entropy
        return float(sum(p * (h - hq) for _, p, hq in self.categorize_outcomes(cell)))

    def reveal_outcomes(self, order: Sequence[int]) -> list[tuple[str, float, float]]:
        """``(description, probability, H(Y | outcome))`` of revealing ``order`` in turn."""
        key = tuple(order)
        if key not in self._revealed:
            self.prefetch(orders=[key])
        return self._revealed[key]

    def reveal_gain(self, order: Sequence[int]) -> float:
        if not order:
            return 0.0
        h = self.belief.entropy
        return float(sum(p * (h - ho) for _, p, ho in self.reveal_outcomes(order)))

    def _categorize_steps(self, cell: int) -> Steps:
        """Categorizing the object at ``cell`` (4.4.1): its original cell's N_c categories,
        weighted by the current marginals, each conditioned on (second level)."""
        state = self.belief.state
        obj = state.object_at(cell)
        if obj is None:
            raise ValueError(f"no object at cell {list(state.cell(cell))}")
        w = obj.origin
        p = self.belief.inference.marginals[w, 1:].astype(float)
        total = p.sum()
        p = p / total if total > 0 else np.full(len(p), 1.0 / len(p))
        evidence, unseen = state.evidence(), state.unseen()
        outcomes = [(q, float(pq)) for q, pq in enumerate(p, start=1) if pq >= TINY]
        infs = yield [(evidence.with_state(w, q), unseen) for q, _ in outcomes]
        return [(q, pq, inf.entropy) for (q, pq), inf in zip(outcomes, infs, strict=True)]

    def _reveal_steps(self, order: tuple[int, ...]) -> Steps:
        """Moving an object out (4.4.2): the cells behind it revealed one by one, outcome
        probabilities chained in reveal order (eq. 4.7)."""
        out: list[tuple[str, float, float]] = []
        if not order:
            return out
        evidence = self.belief.state.evidence()
        unseen = self.belief.state.unseen().copy()
        reach = 1.0  # probability that every earlier revealed cell was free
        inf = self.belief.inference
        h = self.belief.entropy
        for u in order:
            self._progress[order] = (sum(p * (h - ho) for _, p, ho in out), reach,
                                     int(unseen.sum()) - 1)  # U' leaves u out
            p_free = float(inf.marginals[u, 0])
            p_occ = 1.0 - p_free
            gone = unseen.copy()
            gone[u] = False
            free = evidence.with_state(u, 0)
            ask = [(evidence.with_occupied(u), gone)] if p_occ > TINY else []
            if reach * p_free >= TINY:
                ask.append((free, gone))  # the next prefix, or "all free" after the last
            got = (yield ask) if ask else []
            if p_occ > TINY:
                h_occ = got[0].entropy
                if self.target_outcome:
                    p_t = min(float(inf.p_y[u]), p_occ)
                    out.append((f"{u} target", reach * p_t, 0.0))
                    out.append((f"{u} occupied", reach * (p_occ - p_t), h_occ))
                else:
                    out.append((f"{u} occupied", reach * p_occ, h_occ))
            reach *= p_free
            evidence, unseen = free, gone
            if reach < TINY:
                break
            inf = got[-1]
        if reach >= TINY:
            out.append(("all free", reach, inf.entropy))
        return out


@dataclass
class _Pruning:
    """Which pending reveal orders :func:`_lockstep` may stop: those whose gain bound is
    below the best lower bound among the decision's candidates."""

    gains: GainModel
    cost: float  # subtracted from categorize gains, as in the decision
    best: float  # the best known gain of candidates evaluated before

    def __call__(self, done: dict[Any, list[Any]], pending: Iterable[Any]) -> list[Any]:
        g = self.gains
        h = g.belief.entropy
        best = self.best
        for key, out in done.items():
            gain = float(sum(p * (h - ho) for _, p, ho in out))
            best = max(best, gain - self.cost if key[0] >= 0 else gain)
        bounds = {key: g.bounds(key[1:]) for key in pending if key[0] < 0}
        best = max([best, *(low for low, _ in bounds.values())])
        out = [key for key, (_, high) in bounds.items() if high < best - PRUNE_MARGIN]
        for key in out:
            g._pruned[key[1:]] = bounds[key][1]
        return out


def _lockstep(belief: ContextualBelief, gens: dict[K, Steps],
              prune: _Pruning | None = None) -> dict[K, list[Any]]:
    """Run step generators together: each round solves every pending request in one batch
    (without the generators ``prune`` stops between rounds)."""
    done: dict[K, list[Any]] = {}
    pending: dict[K, list[Request]] = {}

    def advance(key: K, gen: Steps, sent: list[Inference] | None) -> None:
        try:
            pending[key] = gen.send(sent) if sent is not None else next(gen)
        except StopIteration as stop:
            done[key] = stop.value
            pending.pop(key, None)

    for key, gen in gens.items():
        advance(key, gen, None)
    solver, target = belief.solver, belief.state.target_category
    while pending:
        if prune is not None:
            for key in prune(done, list(pending)):
                gens[key].close()
                del pending[key]
            if not pending:
                break
        keys = list(pending)
        flat = [r for k in keys for r in pending[k]]
        answers = solver.infer_many(flat, target)
        at = 0
        for k in keys:
            n = len(pending[k])
            advance(k, gens[k], answers[at:at + n])
            at += n
    return done
