"""Loopy belief propagation on the fully connected pairwise MRF, vectorised.

Why our own: no library fits this problem. pgmpy's ``BeliefPropagation`` is
exact junction-tree inference (exponential on a fully connected grid) and its
``BeliefPropagationWithMessagePassing`` refuses loopy graphs; factorgraph 0.0.3
took 0.61 s and 18 iterations for one solve on a 4x5 grid with 6 states;
pgmax needs JAX. Here all ``m (m - 1)`` messages are one ``(m, m, S)`` array
and one iteration is a handful of numpy operations on it (a few milliseconds
per solve on the 4x5 grid; ``bt-clutter bench contextual``).

Sum-product, synchronous ("flooding") schedule, log-domain messages::

    cavity[i, j]  = log u_i + sum_{k != i, j} msg[k, i]
    msg'[i, j, b] = log sum_a psi_ij(a, b) exp(cavity[i, j, a])

normalised to max 0, damped geometrically (``new = (1 - damping) * update +
damping * old``), until the largest change of a log-message is below ``tol``
or ``max_iter`` iterations have run. Hard evidence is the unary ``u`` (a 0/1
mask of allowed states). Messages start uniform unless ``init`` gives others;
the belief layer always starts uniform, because strongly coupled evidence
often has several fixed points and the start would pick one
(:class:`bt_clutter.cooccurrence.solver.Solver`).

On a tree (one pair) the fixed point is the exact marginal; on the loopy grid
it is an approximation, and may not converge at all: how far it is from exact
enumeration and long Gibbs runs, and how often it fails, is the table of
``docs/contextual-accuracy.md`` (``bt-clutter bench contextual --accuracy``).

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.cooccurrence.mrf import grid_mrf
    >>> r = loopy_bp(grid_mrf(ContextModel.build(["A", "B"]), 2, 2))
    >>> r.converged, r.marginals.shape
    (True, (4, 3))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bt_clutter.cooccurrence.mrf import PairwiseMRF

# Not every evidence set converges at these settings (docs/contextual-accuracy.md counts
# them); the Solver detects that and retries with stronger damping, then Gibbs.
DEFAULT_DAMPING = 0.3  # 0.5 needs 1.4x the iterations where 0.3 converges
DEFAULT_TOL = 1e-4  # same decisions as 1e-5 and 1e-6 on sampled searches, 2-3x faster
DEFAULT_MAX_ITER = 200


@dataclass(frozen=True)
class LBPSettings:
    damping: float = DEFAULT_DAMPING
    tol: float = DEFAULT_TOL
    max_iter: int = DEFAULT_MAX_ITER

    def __post_init__(self) -> None:
        if not 0.0 <= self.damping < 1.0:
            raise ValueError(f"damping must be in [0, 1), got {self.damping}")
        if not self.tol > 0:
            raise ValueError(f"tol must be positive, got {self.tol}")
        if self.max_iter < 1:
            raise ValueError(f"max_iter must be at least 1, got {self.max_iter}")


@dataclass(frozen=True, eq=False)
class LBPResult:
    marginals: np.ndarray  # (m, S), rows sum to 1
    messages: np.ndarray  # (m, m, S) log-messages msg[i, j] from i to j
    iterations: int
    converged: bool
    delta: float  # last largest change of a log-message


def loopy_bp(mrf: PairwiseMRF, allowed: np.ndarray | None = None,
             settings: LBPSettings | None = None, init: np.ndarray | None = None) -> LBPResult:
    """Approximate marginals of ``mrf`` given the allowed-state mask ``allowed``."""
    s = settings or LBPSettings()
    m, n = mrf.n_vars, mrf.n_states
    if allowed is None:
        log_u = np.zeros((m, n))
    else:
        allowed = np.asarray(allowed, dtype=bool)
        if allowed.shape != (m, n):
            raise ValueError(f"allowed mask must be ({m}, {n}), got {allowed.shape}")
        if not allowed.any(axis=1).all():
            bad = int(np.flatnonzero(~allowed.any(axis=1))[0])
            raise ValueError(f"evidence leaves variable {bad} no state")
        with np.errstate(divide="ignore"):
            log_u = np.log(allowed.astype(float))
    if m == 1:
        p = np.exp(log_u - log_u.max(axis=1, keepdims=True))
        return LBPResult(p / p.sum(axis=1, keepdims=True), np.zeros((1, 1, n)), 0, True, 0.0)
    tables, index = mrf.directed
    stacked = np.concatenate(list(tables), axis=1)  # (S, K * S): every table side by side
    rows = np.arange(m * m) * len(tables) + index.ravel()  # row of (i, j)'s table product
    msg = np.zeros((m, m, n)) if init is None else np.array(init, dtype=float)
    if msg.shape != (m, m, n):
        raise ValueError(f"init messages must be ({m}, {m}, {n}), got {msg.shape}")
    diag = np.arange(m)
    msg[diag, diag] = 0.0
    delta = np.inf
    it = 0
    converged = False
    for it in range(1, s.max_iter + 1):  # noqa: B007 - the count is returned
        belief = log_u + msg.sum(axis=0)  # (m, S): unary + all incoming
        belief -= belief.max(axis=1, keepdims=True)
        # cavity[i, j] = belief_i without j's message. Messages are bounded by the log
        # ratio of the largest to smallest potential, so exp() stays in range.
        cavity = belief[:, None, :] - msg.transpose(1, 0, 2)
        p = np.exp(cavity).reshape(m * m, n)
        products = (p @ stacked).reshape(m * m * len(tables), n)
        new = np.log(products.take(rows, axis=0)).reshape(m, m, n)
        new -= new[:, :, :1]  # normalise: log-message of state 0 is 0 (cheaper than a max)
        new[diag, diag] = 0.0
        if s.damping:
            new = (1.0 - s.damping) * new + s.damping * msg
        delta = float(np.abs(new - msg).max())
        msg = new
        if delta < s.tol:
            converged = True
            break
    belief = log_u + msg.sum(axis=0)
    belief -= belief.max(axis=1, keepdims=True)
    p = np.exp(belief)
    return LBPResult(p / p.sum(axis=1, keepdims=True), msg, it, converged, delta)
