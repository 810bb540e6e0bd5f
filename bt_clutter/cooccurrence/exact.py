"""Exact marginals by enumeration, for grids small enough (tests and tiny worlds).

The MRF of eq. 4.1 has ``S ** m`` joint states; only those the evidence allows
are enumerated (a mixed-radix count over each cell's allowed states, in
chunks), so a 3x3 grid with the default context's 6 states has 6 ** 9 = 10
million states without evidence but 6 ** 6 * 5 ** 2 = 1.2 million on a first
view with two objects and a free cell in front. This is the oracle LBP and
the gains are checked against (``docs/contextual-accuracy.md``).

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


def allowed_states(choices: list[np.ndarray], start: int, stop: int) -> np.ndarray:
    """Rows ``start..stop`` of the joint states with cell ``v`` in ``choices[v]``, (N, m)
    (lexicographic in the choice indices)."""
    idx = np.arange(start, stop, dtype=np.int64)
    out = np.empty((len(idx), len(choices)), dtype=np.int64)
    for v in range(len(choices) - 1, -1, -1):
        idx, k = np.divmod(idx, len(choices[v]))
        out[:, v] = choices[v][k]
    return out


def exact_distribution(mrf: PairwiseMRF, allowed: np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """All joint states the evidence allows and their probabilities."""
    m, n = mrf.n_vars, mrf.n_states
    mask = np.ones((m, n), dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)
    choices = [np.flatnonzero(mask[v]) for v in range(m)]
    if any(len(c) == 0 for c in choices):
        raise ValueError("the evidence has probability zero")
    total = int(np.prod([len(c) for c in choices], dtype=np.float64))
    if total > MAX_STATES:
        raise ValueError(f"{total} joint states are too many to enumerate")
    xs, logps = [], []
    for start in range(0, total, CHUNK):
        x = allowed_states(choices, start, min(total, start + CHUNK))
        xs.append(x)
        logps.append(mrf.log_score(x))
    x = np.concatenate(xs)
    lp = np.concatenate(logps)
    p = np.exp(lp - lp.max())
    return x, p / p.sum()


def exact_marginals(mrf: PairwiseMRF, allowed: np.ndarray | None = None) -> np.ndarray:
    """(m, S) exact marginals given the allowed-state mask.

    The joint log-probability of every allowed state is one dense array with an
    axis per cell (its allowed states), the sum of the pair tables broadcast over
    it: a few additions over the array per pair, no per-state indexing."""
    m, n = mrf.n_vars, mrf.n_states
    mask = np.ones((m, n), dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)
    choices = [np.flatnonzero(mask[v]) for v in range(m)]
    if any(len(c) == 0 for c in choices):
        raise ValueError("the evidence has probability zero")
    shape = [len(c) for c in choices]
    total = int(np.prod(shape, dtype=np.float64))
    if total > MAX_STATES:
        raise ValueError(f"{total} joint states are too many to enumerate")
    logt = np.log(mrf.tables)
    logp = np.zeros(shape)
    for (i, j), t in zip(mrf.pairs, mrf.table_index, strict=True):
        view = [1] * m
        view[i], view[j] = shape[i], shape[j]
        logp += logt[t][np.ix_(choices[i], choices[j])].reshape(view)
    p = np.exp(logp - logp.max())
    p /= p.sum()
    out = np.zeros((m, n))
    for v in range(m):
        out[v, choices[v]] = p.sum(axis=tuple(k for k in range(m) if k != v))
    return out
