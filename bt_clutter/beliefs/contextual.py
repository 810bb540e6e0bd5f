"""The contextual belief b(X): a search state plus loopy BP on the co-occurrence MRF.

:func:`infer` conditions the MRF on the state's evidence (eq. 4.6), runs loopy
BP and derives ``P_Y`` (eq. 4.3) and ``H(Y)`` (eq. 4.4).
:class:`ContextualBelief` bundles the state with that inference and with what
produced it (context, MRF, LBP settings), so a planner can condition further
(the two levels of inference of 4.4.1) without knowing where the belief came
from. Perception builds one per observation; task nodes read it.

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.beliefs.search_state import SearchState
    >>> model = ContextModel.build(["A", "B"], groups=[])
    >>> s = SearchState.empty(2, 2, target_category=2).observed(
    ...     free=[(0, 1)], objects={(0, 0): "obj0"})
    >>> b = ContextualBelief.create(s, model)
    >>> round(float(b.p_y.sum()), 6), b.state.unseen_cells()
    (1.0, [2, 3])
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from bt_clutter.beliefs.search_state import SearchState
from bt_clutter.cooccurrence.lbp import LBPSettings
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.solver import FallbackSettings, Inference, Solver


@dataclass(frozen=True, eq=False)
class ContextualBelief:
    state: SearchState
    model: ContextModel
    solver: Solver
    inference: Inference

    @classmethod
    def create(cls, state: SearchState, model: ContextModel, settings: LBPSettings | None = None,
               solver: Solver | None = None, method: str = "lbp",
               fallback: FallbackSettings | None = None) -> ContextualBelief:
        if solver is None or (solver.mrf.rows, solver.mrf.cols) != (state.rows, state.cols):
            solver = Solver(grid_mrf(model, state.rows, state.cols), settings, method,
                            fallback or FallbackSettings())
        inf = solver.infer(state.evidence(), state.unseen(), state.target_category)
        return cls(state, model, solver, inf)

    def updated(self, state: SearchState) -> ContextualBelief:
        """The belief of a new state (same context, MRF and solver)."""
        inf = self.solver.infer(state.evidence(), state.unseen(), state.target_category)
        return replace(self, state=state, inference=inf)

    def with_categories(self, categories: Mapping[str, str]) -> ContextualBelief:
        """The belief after a categorizer said ``label -> category name`` (re-inferred)."""
        state = self.state
        for label, name in categories.items():
            state = state.with_category(label, self.model.state_of(name))
        return self.updated(state)

    @property
    def p_y(self) -> np.ndarray:
        """The last inference's P_Y, (m,): where the target is, per cell."""
        return self.inference.p_y

    @property
    def entropy(self) -> float:
        """H(Y) of the last inference: the uncertainty about where the target is."""
        return self.inference.entropy

    @property
    def target_visible(self) -> bool:
        """Whether the target has been seen (the search is over)."""
        return self.state.target_visible

    def find(self, label: str) -> tuple[int, int] | None:
        """The cell of a seen object (``find("target")`` ends the search)."""
        o = self.state.objects.get(label)
        return None if o is None or o.cell is None else self.state.cell(o.cell)

    @property
    def explored(self) -> bool:
        return self.state.unknown_count == 0

    @property
    def unknown_count(self) -> int:
        """How many cells are still unknown."""
        return self.state.unknown_count


def as_contextual(belief: object) -> ContextualBelief | None:
    """The contextual belief of ``belief``: itself, or its ``contextual`` part (the
    grid world's belief wraps one; so may any world's perception)."""
    if isinstance(belief, ContextualBelief):
        return belief
    inner = getattr(belief, "contextual", None)
    return inner if isinstance(inner, ContextualBelief) else None


def as_search_state(belief: object) -> SearchState | None:
    """The search state of a belief (a SearchState, a ContextualBelief or a wrapper)."""
    if isinstance(belief, SearchState):
        return belief
    cb = as_contextual(belief)
    return None if cb is None else cb.state
