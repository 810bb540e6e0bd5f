"""The contextual belief b(X): a search state plus loopy BP on the co-occurrence MRF.

:func:`infer` conditions the MRF on the state's evidence (eq. 4.6), runs loopy
BP and derives ``P_Y`` (eq. 4.3) and ``H(Y)`` (eq. 4.4).
:class:`ContextualBelief` bundles the state with that inference and with what
produced it (context, MRF, LBP settings), so a planner can condition further
(the two levels of inference of 4.4.1) without knowing where the belief came
from. Perception builds one per observation; task nodes read it.

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.cooccurrence.search_state import SearchState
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

from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.lbp import LBPResult, LBPSettings, loopy_bp
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import PairwiseMRF, grid_mrf
from bt_clutter.cooccurrence.search_state import SearchState
from bt_clutter.cooccurrence.target import entropy, target_distribution


@dataclass(frozen=True, eq=False)
class Inference:
    """One conditioned solve: marginals, P_Y and H(Y) for one evidence and one U."""

    marginals: np.ndarray  # (m, S)
    p_y: np.ndarray  # (m,)
    entropy: float
    lbp: LBPResult


METHODS: tuple[str, ...] = ("lbp", "exact")


class Solver:
    """Conditioned inference on one MRF, cached by evidence.

    Every solve starts from uniform messages. Under the designed potentials about
    a third to a half of the evidence sets met in a search have several LBP fixed
    points (measured from random starts); warm-starting from an earlier solve
    would make a belief depend on the order beliefs were computed in, not only
    on the evidence, and the tree and the direct loop could then disagree.

    ``method: exact`` enumerates instead (grids of up to about 10 cells), the
    oracle of the tests and an option for tiny worlds.

    The cache holds the last ``cache_size`` solves (a decision conditions on the
    same few evidence sets many times: each categorize outcome, each revealed
    prefix of a column)."""

    cache_size = 1024

    def __init__(self, mrf: PairwiseMRF, settings: LBPSettings | None = None,
                 method: str = "lbp") -> None:
        if method not in METHODS:
            raise ValueError(f"inference method must be one of {METHODS}, got {method!r}")
        self.mrf = mrf
        self.settings = settings or LBPSettings()
        self.method = method
        self._cache: dict[object, LBPResult] = {}
        self.solves = 0
        self.iterations = 0

    def solve(self, evidence: Evidence) -> LBPResult:
        key = evidence.key()
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        allowed = evidence.allowed(self.mrf.n_vars, self.mrf.n_states)
        if self.method == "exact":
            m, n = self.mrf.n_vars, self.mrf.n_states
            result = LBPResult(exact_marginals(self.mrf, allowed), np.zeros((m, m, n)), 0, True,
                               0.0)
        else:
            result = loopy_bp(self.mrf, allowed, self.settings)
        self.solves += 1
        self.iterations += result.iterations
        if len(self._cache) >= self.cache_size:
            self._cache.clear()
        self._cache[key] = result
        return result

    def infer(self, evidence: Evidence, unseen: np.ndarray, target_state: int) -> Inference:
        r = self.solve(evidence)
        p_y = target_distribution(r.marginals, target_state, unseen)
        return Inference(r.marginals, p_y, entropy(p_y), r)


@dataclass(frozen=True, eq=False)
class ContextualBelief:
    state: SearchState
    model: ContextModel
    solver: Solver
    inference: Inference

    @classmethod
    def create(cls, state: SearchState, model: ContextModel, settings: LBPSettings | None = None,
               solver: Solver | None = None, method: str = "lbp") -> ContextualBelief:
        if solver is None or (solver.mrf.rows, solver.mrf.cols) != (state.rows, state.cols):
            solver = Solver(grid_mrf(model, state.rows, state.cols), settings, method)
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
    def mrf(self) -> PairwiseMRF:
        return self.solver.mrf

    @property
    def marginals(self) -> np.ndarray:
        return self.inference.marginals

    @property
    def p_y(self) -> np.ndarray:
        return self.inference.p_y

    @property
    def entropy(self) -> float:
        return self.inference.entropy

    @property
    def target_visible(self) -> bool:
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
