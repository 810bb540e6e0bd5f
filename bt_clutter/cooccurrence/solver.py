"""Conditioned inference on the co-occurrence MRF that knows when loopy BP failed, cached by evidence.

:class:`Solver` conditions the MRF on an evidence set (eq. 4.6) and returns
marginals it can stand behind, as a :class:`Solve`:

1. loopy BP with the configured settings (``method: lbp``);
2. if it did not converge (``LBPResult.converged`` false: the messages still
   change by more than ``tol`` after ``max_iter`` iterations, so the marginals
   are whatever the last iteration left), loopy BP again from uniform messages
   with each of :attr:`FallbackSettings.dampings` in turn (``lbp-damped``);
3. if none converged, the project's Gibbs sampler
   (:func:`~bt_clutter.cooccurrence.gibbs.gibbs_marginals`, ``gibbs``): seeded
   by the evidence itself and capped in sweeps, not wall time, so a run is
   deterministic and a belief depends on its evidence only.

A non-converged LBP result never leaves the solver: no belief, and so no
decision, is built on one. Every fallback is counted (:class:`SolverStats`),
and the counts reach the run's metrics and recording through the task nodes.
How far each method is from exact inference: ``docs/contextual-accuracy.md``.

:meth:`Solver.solve_many` serves a planning decision's tens of conditioned
solves at once: uncached sets run as one batched LBP computation, in the
linear domain (:mod:`~bt_clutter.cooccurrence.lbp_linear`: the same update and
fixed points, arithmetic damping, no exponential or logarithm per message;
about 3x faster on 6x8) or, with ``linear=False``, in the log domain
(:mod:`~bt_clutter.cooccurrence.lbp_batch`, each member with its solo result),
and a set that renames exchangeable categories of another is answered by
permuting that one's marginals (:mod:`~bt_clutter.cooccurrence.symmetry`).
Batching and sharing can be switched off (``batch``, ``symmetry``), which is
the path the benchmark compares against (``bt-clutter bench contextual
--growth``, ``--same-decisions``). Solo solves and the damped retries are
log-domain.

:meth:`Solver.infer` derives ``P_Y`` (eq. 4.3) and ``H(Y)`` (eq. 4.4) as an
:class:`Inference`. The contextual belief
(:class:`bt_clutter.beliefs.contextual.ContextualBelief`) holds one solver, so a
planner can condition further (the two levels of inference of 4.4.1) without
knowing where the belief came from.

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.cooccurrence.mrf import grid_mrf
    >>> s = Solver(grid_mrf(ContextModel.build(["A", "B"]), 2, 2),
    ...            LBPSettings(max_iter=1), fallback=FallbackSettings(dampings=(), sweeps=20))
    >>> r = s.solve(Evidence())
    >>> r.method, r.attempts[0].converged, s.stats.gibbs
    ('gibbs', False, 1)
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.gibbs import gibbs_marginals
from bt_clutter.cooccurrence.lbp import LBPResult, LBPSettings, loopy_bp
from bt_clutter.cooccurrence.lbp_batch import loopy_bp_batch
from bt_clutter.cooccurrence.lbp_linear import fits, loopy_bp_linear_batch
from bt_clutter.cooccurrence.mrf import PairwiseMRF
from bt_clutter.cooccurrence.symmetry import canonical, exchangeable_classes
from bt_clutter.cooccurrence.target import entropy, target_distribution

METHODS: tuple[str, ...] = ("lbp", "exact")
SOLVE_METHODS: tuple[str, ...] = ("lbp", "lbp-damped", "gibbs", "exact")


@dataclass(frozen=True)
class FallbackSettings:
    """What the solver does when loopy BP does not converge.

    ``dampings``: retried in turn, each for up to ``retry_max_iter`` iterations
    (stronger damping slows the oscillation of messages that a flooding schedule
    sets off under strong potentials); then Gibbs with ``chains`` chains,
    ``burn_in`` + ``sweeps`` sweeps each, seeded with ``seed`` and the evidence."""

    dampings: tuple[float, ...] = (0.6, 0.85)
    retry_max_iter: int = 1000
    chains: int = 16
    burn_in: int = 200  # single-site Gibbs mixes slowly under strong potentials
    sweeps: int = 800
    seed: int = 0

    def __post_init__(self) -> None:
        for d in self.dampings:
            if not 0.0 <= d < 1.0:
                raise ValueError(f"damping must be in [0, 1), got {d}")
        if self.retry_max_iter < 1 or self.chains < 1 or self.sweeps < 1 or self.burn_in < 0:
            raise ValueError("retry_max_iter, chains and sweeps must be at least 1, burn_in >= 0")


@dataclass(frozen=True)
class Attempt:
    """One loopy-BP run of a solve."""

    damping: float
    iterations: int
    converged: bool
    delta: float  # last largest change of a log-message


@dataclass(frozen=True, eq=False)
class Solve:
    """The marginals of one evidence set and how they were obtained."""

    marginals: np.ndarray  # (m, S), rows sum to 1
    method: str  # lbp | lbp-damped | gibbs | exact
    attempts: tuple[Attempt, ...] = ()  # every LBP run, in order
    sweeps: int = 0  # Gibbs sweeps (all chains) when method is gibbs
    spread: float = 0.0  # Gibbs: largest standard error of a marginal between chains

    @property
    def iterations(self) -> int:
        return sum(a.iterations for a in self.attempts)

    @property
    def fallback(self) -> bool:
        """LBP at the configured settings did not converge."""
        return self.method in ("lbp-damped", "gibbs")

    def describe(self) -> str:
        runs = ", ".join(f"damping {a.damping:g}: {a.iterations} it "
                         f"{'converged' if a.converged else f'not converged (delta {a.delta:.2g})'}"
                         for a in self.attempts)
        if self.method == "gibbs":
            return f"gibbs ({self.sweeps} sweeps, spread {self.spread:.3f}) after LBP {runs}"
        return f"{self.method} ({runs})" if runs else self.method


@dataclass
class SolverStats:
    """Counts of a solver's work (the run's metrics ``lbp_*``)."""

    solves: int = 0  # evidence sets solved (LBP runs or enumerations)
    iterations: int = 0
    # Per evidence set answered, a set answered by renaming another's solve (symmetric)
    # counting as that solve did, so the counts do not depend on the sharing:
    nonconverged: int = 0  # sets whose first LBP run did not converge
    retried: int = 0  # ... and that a damped retry then solved
    gibbs: int = 0  # ... and that fell back to Gibbs
    gibbs_sweeps: int = 0
    symmetric: int = 0  # answers permuted from the solve of a renamed evidence set

    def as_metrics(self) -> dict[str, int]:
        return {"lbp_nonconverged": self.nonconverged, "lbp_retried": self.retried,
                "lbp_gibbs": self.gibbs, "lbp_gibbs_sweeps": self.gibbs_sweeps}


@dataclass(frozen=True, eq=False)
class Inference:
    """One conditioned solve: marginals, P_Y and H(Y) for one evidence and one U."""

    marginals: np.ndarray  # (m,  S)
    p_y: np.ndarray  # (m,)
    entropy: float
    solve: Solve


def evidence_seed(key: object, seed: int = 0) -> np.random.Generator:
    """A generator that depends on the evidence only (and ``seed``), not on call order."""
    return np.random.default_rng([seed, zlib.crc32(repr(key).encode())])


@dataclass(eq=False)
class Solver:
    """Conditioned inference on one MRF, cached by evidence.

    Every solve starts from uniform messages. Under the designed potentials about
    a third to a half of the evidence sets met in a search have several LBP fixed
    points (measured from random starts); warm-starting from an earlier solve
    would make a belief depend on the order beliefs were computed in, not only
    on the evidence, and the tree and the direct loop could then disagree. The
    Gibbs fallback is seeded by the evidence for the same reason.

    ``method: exact`` enumerates instead (grids of up to about 10 cells), the
    oracle of the tests and an option for tiny worlds.

    The cache holds the last ``cache_size`` solves (a decision conditions on the
    same few evidence sets many times: each categorize outcome, each revealed
    prefix of a column)."""

    mrf: PairwiseMRF
    settings: LBPSettings | None = None  # None: the defaults
    method: str = "lbp"
    fallback: FallbackSettings = field(default_factory=FallbackSettings)
    stats: SolverStats = field(default_factory=SolverStats)
    cache_size: int = 1024
    batch: bool = True  # False: solve one evidence set at a time (the benchmark's baseline)
    symmetry: bool = True  # False: no sharing between renamed categories (the baseline)
    linear: bool = True  # batched solves in the linear domain (lbp_linear); False: log domain

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"inference method must be one of {METHODS}, got {self.method!r}")
        self.lbp: LBPSettings = self.settings or LBPSettings()
        self._cache: dict[object, Solve] = {}
        self._classes = (exchangeable_classes(self.mrf) if self.symmetry and self.method == "lbp"
                         else ())
        self._linear = self.linear and fits(self.mrf)

    def solve(self, evidence: Evidence) -> Solve:
        return self.solve_many([evidence])[0]

    def solve_many(self, evidences: Sequence[Evidence]) -> list[Solve]:
        """The solve of each evidence set: cached, else solved, the uncached ones together.

        With ``batch`` they run as one batched LBP computation
        (:func:`~bt_clutter.cooccurrence.lbp_linear.loopy_bp_linear_batch`, or with
        ``linear=False`` :func:`~bt_clutter.cooccurrence.lbp_batch.loopy_bp_batch`, which
        gives each the result, fallbacks and counts of its solo run). With ``symmetry`` an
        evidence set is solved in its canonical form
        (:func:`~bt_clutter.cooccurrence.symmetry.canonical`), so sets that differ
        by renaming exchangeable categories share one solve (counted in
        ``stats.symmetric``, not in ``stats.solves``)."""
        out: dict[object, Solve] = {}
        plan: list[tuple[object, object, np.ndarray | None]] = []  # key, canonical key, sigma
        need: dict[object, Evidence] = {}
        planned: set[object] = set()
        for e in evidences:
            key = e.key()
            if key in out or key in planned:
                continue
            hit = self._cache.get(key)
            if hit is not None:
                out[key] = hit
                continue
            canon, sigma = canonical(e, self._classes, self.mrf.n_states)
            ckey = canon.key()
            identity = ckey == key
            base = self._cache.get(ckey)
            if base is not None:
                out[ckey] = base
            elif ckey not in need:
                need[ckey] = e if identity else canon
            plan.append((key, ckey, None if identity else sigma))
            planned.add(key)
        out.update(self._run(need))
        for k, ck, perm in plan:
            if perm is not None:
                solved = out[ck]
                self.stats.symmetric += 1
                # the fallback counts are per evidence set, as if it had been solved alone
                self.stats.nonconverged += solved.fallback
                self.stats.retried += solved.method == "lbp-damped"
                self.stats.gibbs += solved.method == "gibbs"
                out[k] = self._cache_put(k, replace(solved, marginals=solved.marginals[:, perm]))
        return [out[e.key()] for e in evidences]

    def _run(self, need: dict[object, Evidence]) -> dict[object, Solve]:
        n, s = self.mrf.n_states, self.mrf.n_vars
        masks = {k: e.allowed(s, n) for k, e in need.items()}
        if self.method == "exact":
            return {k: self._store(k, Solve(exact_marginals(self.mrf, a), "exact"))
                    for k, a in masks.items()}
        if not self.batch or not masks:
            return {k: self._store(k, self._settle(a, k, loopy_bp(self.mrf, a, self.lbp)))
                    for k, a in masks.items()}
        kernel = loopy_bp_linear_batch if self._linear else loopy_bp_batch
        runs = kernel(self.mrf, np.stack(list(masks.values())), self.lbp)
        return {k: self._store(k, self._settle(a, k, r))
                for (k, a), r in zip(masks.items(), runs, strict=True)}

    def _store(self, key: object, result: Solve) -> Solve:
        self.stats.solves += 1
        self.stats.iterations += result.iterations
        return self._cache_put(key, result)

    def _cache_put(self, key: object, result: Solve) -> Solve:
        if len(self._cache) >= self.cache_size:
            self._cache.clear()
        self._cache[key] = result
        return result

    def _settle(self, allowed: np.ndarray, key: object, r: LBPResult) -> Solve:
        """The solve, given the first LBP run ``r`` (at the configured settings)."""
        s = self.lbp
        attempts = [Attempt(s.damping, r.iterations, r.converged, r.delta)]
        if r.converged:
            return Solve(r.marginals, "lbp", tuple(attempts))
        self.stats.nonconverged += 1
        f = self.fallback
        for damping in f.dampings:
            retry = LBPSettings(damping, s.tol, f.retry_max_iter)
            r = loopy_bp(self.mrf, allowed, retry)
            attempts.append(Attempt(damping, r.iterations, r.converged, r.delta))
            if r.converged:
                self.stats.retried += 1
                return Solve(r.marginals, "lbp-damped", tuple(attempts))
        marginals, spread = gibbs_marginals(self.mrf, allowed, evidence_seed(key, f.seed),
                                            chains=f.chains, burn_in=f.burn_in, sweeps=f.sweeps)
        sweeps = f.chains * (f.burn_in + f.sweeps)
        self.stats.gibbs += 1
        self.stats.gibbs_sweeps += sweeps
        return Solve(marginals, "gibbs", tuple(attempts), sweeps, spread)

    def infer(self, evidence: Evidence, unseen: np.ndarray, target_state: int) -> Inference:
        r = self.solve(evidence)
        p_y = target_distribution(r.marginals, target_state, unseen)
        return Inference(r.marginals, p_y, entropy(p_y), r)

    def infer_many(self, requests: Sequence[tuple[Evidence, np.ndarray]], target_state: int
                   ) -> list[Inference]:
        """:meth:`infer` of each ``(evidence, unseen)``, solved by :meth:`solve_many`."""
        solves = self.solve_many([e for e, _ in requests])
        out = []
        for (_, unseen), r in zip(requests, solves, strict=True):
            p_y = target_distribution(r.marginals, target_state, unseen)
            out.append(Inference(r.marginals, p_y, entropy(p_y), r))
        return out
