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
K = TypeVar("K")


@dataclass
class GainModel:
    """Eq. 4.5 gains on one belief, with the conditioned solves shared and cached."""

    belief: ContextualBelief
    target_outcome: bool = False
    _categorized: dict[int, list[tuple[int, float, float]]] = field(default_factory=dict)
    _revealed: dict[tuple[int, ...], list[tuple[str, float, float]]] = field(default_factory=dict)

    def prefetch(self, cells: Iterable[int] = (), orders: Iterable[Sequence[int]] = ()) -> None:
        """Compute the outcomes of categorizing ``cells`` and of revealing ``orders``
        together, one batched solve per round."""
        gens: dict[tuple[int, ...], Steps] = {}  # (cell,) or (-1, *order): never equal
        for c in cells:
            if c not in self._categorized:
                gens[(c,)] = self._categorize_steps(c)
        for o in orders:
            if tuple(o) not in self._revealed:
                gens.setdefault((-1, *o), self._reveal_steps(tuple(o)))
        for key, out in _lockstep(self.belief, gens).items():
            if key[0] >= 0:
                self._categorized[key[0]] = out
            else:
                self._revealed[key[1:]] = out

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
        for u in order:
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


def _lockstep(belief: ContextualBelief, gens: dict[K, Steps]) -> dict[K, list[Any]]:
    """Run step generators together: each round solves every pending request in one batch."""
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
        keys = list(pending)
        flat = [r for k in keys for r in pending[k]]
        answers = solver.infer_many(flat, target)
        at = 0
        for k in keys:
            n = len(pending[k])
            advance(k, gens[k], answers[at:at + n])
            at += n
    return done
