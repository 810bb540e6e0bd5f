"""Exact marginals by enumeration, for grids small enough (tests and tiny worlds).

The MRF of eq. 4.1 has ``S ** m`` joint states; a 3x3 grid with 3 categories
has 4 ** 9 = 262 144, enumerated in chunks. This is the oracle LBP and the
gains are checked against.

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.cooccurrence.mrf import grid_mrf
    >>> p = exact_marginals(grid_mrf(ContextModel.build(["A"]), 1, 2))
    >>> p.shape, bool(abs(p.sum() - 2) < 1e-12)
    ((2, 2), True)
"""

from __future__ import annotations

import numpy as np

from bt_clutter.cooccurrence.mrf import PairwiseMRF

MAX_STATES = 20_000_000
CHUNK = 1 << 18


def joint_states(n_vars: int, n_states: int, start: int = 0, stop: int | None = None) -> np.ndarray:
    """Rows ``start..stop`` of every joint state in lexicographic order, (N, m) int."""
    stop = n_states ** n_vars if stop is None else stop
    idx = np.arange(start, stop, dtype=np.int64)
    out = np.empty((len(idx), n_vars), dtype=np.int64)
    for v in range(n_vars - 1, -1, -1):
        idx, out[:, v] = np.divmod(idx, n_states)
    return out


def exact_distribution(mrf: PairwiseMRF, allowed: np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """All joint states with nonzero probability and their probabilities."""
    m, n = mrf.n_vars, mrf.n_states
    total = n ** m
    if total > MAX_STATES:
        raise ValueError(f"{total} joint states are too many to enumerate")
    xs, logps = [], []
    for start in range(0, total, CHUNK):
        x = joint_states(m, n, start, min(total, start + CHUNK))
        if allowed is not None:
            ok = np.asarray(allowed, dtype=bool)[np.arange(m), x].all(axis=1)
            x = x[ok]
        if len(x):
            xs.append(x)
            logps.append(mrf.log_score(x))
    if not xs:
        raise ValueError("the evidence has probability zero")
    x = np.concatenate(xs)
    lp = np.concatenate(logps)
    p = np.exp(lp - lp.max())
    return x, p / p.sum()


def exact_marginals(mrf: PairwiseMRF, allowed: np.ndarray | None = None) -> np.ndarray:
    """(m, S) exact marginals given the allowed-state mask."""
    x, p = exact_distribution(mrf, allowed)
    out = np.zeros((mrf.n_vars, mrf.n_states))
    for v in range(mrf.n_vars):
        out[v] = np.bincount(x[:, v], weights=p, minlength=mrf.n_states)
    return out
