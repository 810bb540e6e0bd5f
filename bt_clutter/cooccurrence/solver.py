"""Conditioned inference on the co-occurrence MRF: loopy BP (or exact enumeration), cached by evidence.

:class:`Solver` conditions the MRF on an evidence set (eq. 4.6), runs loopy BP
and derives ``P_Y`` (eq. 4.3) and ``H(Y)`` (eq. 4.4) as an :class:`Inference`.
The contextual belief (:class:`bt_clutter.beliefs.contextual.ContextualBelief`)
holds one solver, so a planner can condition further (the two levels of
inference of 4.4.1) without knowing where the belief came from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.lbp import LBPResult, LBPSettings, loopy_bp
from bt_clutter.cooccurrence.mrf import PairwiseMRF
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
