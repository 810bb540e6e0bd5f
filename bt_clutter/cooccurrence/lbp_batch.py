"""Loopy BP of many evidence sets on one MRF at once: a decision's solves as one computation.

Why: a contextual planning decision conditions the same MRF on tens of
evidence sets (one per categorize outcome and revealed prefix). Solved one at a
time (:func:`~bt_clutter.cooccurrence.lbp.loopy_bp`) each iteration is a dozen
numpy calls whose fixed cost is as large as their arithmetic on a 4x5 grid.
Here a window of members advances together on a leading batch axis; a member
leaves the window at the iteration where its own messages pass the
convergence test (or at ``max_iter``), exactly as its solo run would, and the
next queued member takes its place (``window`` caps the working set, so the
arrays stay in cache on big grids).

The arithmetic per member is :func:`loopy_bp`'s, operation for operation, on
arrays with one more axis, so every member's marginals and messages equal its
solo run's (to 1e-12 in ``tests/cooccurrence/test_lbp_batch.py``; bit for bit
in practice), with the same iteration count and convergence verdict. The
solver's default batch is the linear-domain kernel
(:mod:`~bt_clutter.cooccurrence.lbp_linear`, about 3x faster on 6x8, the same
fixed points but not the same rounding); this one is its exact variant,
``Solver(linear=False)``.

Tried and dropped: storing only states 1..S-1 (a log-message of state 0 is 0)
and one logarithm of ``P_b / P_0`` instead of two. They save a sixth of the
exponentials and logarithms but were no faster on the 4x5 and 6x8 grids, and
they change the rounding, which moves an LBP fixed point
along a near-neutral direction by up to 2e-5 in a marginal (two exchangeable
categories at 0.496 each), more than the tests' 1e-12.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from bt_clutter.cooccurrence.lbp import LBPResult, LBPSettings, loopy_bp
from bt_clutter.cooccurrence.mrf import PairwiseMRF

# Members iterated together, at most WINDOW, and fewer on big grids so that about
# WINDOW_ELEMENTS message entries are in flight. Measured in CPU time on 24 solves of a
# first decision: 4 members beat 1, 2 and 8 on 4x5 (1.4x over 1) and on 6x8 (1.1x);
# 8 were slower on both (the table products, 4 x m^2 x S per member, leave the cache).
WINDOW = 4
WINDOW_ELEMENTS = 1 << 16


class _Tables:
    """What one iteration needs from the MRF, precomputed (as :func:`loopy_bp` does, but
    without the table of ones when only the diagonal uses it: its messages are zeroed)."""

    def __init__(self, mrf: PairwiseMRF) -> None:
        tables, index = mrf.directed
        m = mrf.n_vars
        diag = np.arange(m)
        off = index.copy()
        off[diag, diag] = 0
        if not (off == len(tables) - 1).any():
            index, tables = off, tables[:-1]
        self.stacked = np.concatenate(list(tables), axis=1)  # (S, K * S)
        self.rows = np.arange(m * m) * len(tables) + index.ravel()
        self.k, self.m, self.n = len(tables), m, mrf.n_states


def _step(t: _Tables, msg: np.ndarray, log_u: np.ndarray, damping: float
          ) -> tuple[np.ndarray, np.ndarray]:
    """One damped flooding iteration of every member: ``(new messages, largest change)``;
    ``msg`` is (b, m, m, S), :func:`loopy_bp`'s messages with a batch axis. The same
    operations as :func:`loopy_bp`'s, in place where it can."""
    b, m, n = len(msg), t.m, t.n
    belief = log_u + msg.sum(axis=1)  # (b, m, S): unary + all incoming
    belief -= belief.max(axis=2, keepdims=True)
    cavity = belief[:, :, None, :] - msg.transpose(0, 2, 1, 3)
    p = np.exp(cavity, out=cavity).reshape(b * m * m, n)
    products = (p @ t.stacked).reshape(b * m * m * t.k, n)
    rows = t.rows if b == 1 else (np.arange(b)[:, None] * (m * m * t.k) + t.rows).ravel()
    new = products.take(rows, axis=0)
    np.log(new, out=new)
    new = new.reshape(b, m, m, n)
    new -= new[..., :1]
    diag = np.arange(m)
    new[:, diag, diag] = 0.0
    if damping:
        new *= 1.0 - damping
        new += damping * msg
    change = new - msg
    deltas = np.abs(change, out=change).reshape(b, -1).max(axis=1)
    return new, deltas


def checked_masks(mrf: PairwiseMRF, allowed: np.ndarray) -> np.ndarray:
    """``allowed`` as a bool ``(B, m, S)`` array; ValueError when its shape is not that or
    a mask leaves a variable no state."""
    m, n = mrf.n_vars, mrf.n_states
    allowed = np.asarray(allowed, dtype=bool)
    if allowed.ndim != 3 or allowed.shape[1:] != (m, n):
        raise ValueError(f"allowed masks must be (B, {m}, {n}), got {allowed.shape}")
    empty = ~allowed.any(axis=2)
    if empty.any():
        k, bad = (int(v[0]) for v in np.nonzero(empty))
        raise ValueError(f"evidence {k} leaves variable {bad} no state")
    return allowed


def loopy_bp_batch(mrf: PairwiseMRF, allowed: np.ndarray, settings: LBPSettings | None = None,
                   window: int | None = None) -> list[LBPResult]:
    """:func:`loopy_bp` of each mask ``allowed[k]`` (shape ``(B, m, S)``), uniform start.

    ``window``: members iterated together (default ``WINDOW``, fewer on grids where
    that would put more than ``WINDOW_ELEMENTS`` message entries in flight)."""
    s = settings or LBPSettings()
    m, n = mrf.n_vars, mrf.n_states
    allowed = checked_masks(mrf, allowed)
    if m == 1:
        return [loopy_bp(mrf, a, s) for a in allowed]
    t = _Tables(mrf)
    with np.errstate(divide="ignore"):
        log_u_all = np.log(allowed.astype(float))
    out: list[LBPResult | None] = [None] * len(allowed)

    def finish(ids: np.ndarray, msg: np.ndarray, its: np.ndarray, converged: np.ndarray,
               deltas: np.ndarray) -> None:
        _finish(out, ids, msg, log_u_all[ids], its, converged, deltas)

    iterate_windowed(len(allowed), window or window_for(m, n),
                     lambda k: np.zeros((k, m, m, n)),
                     lambda msg, ids: _step(t, msg, log_u_all[ids], s.damping), finish, s)
    return [r for r in out if r is not None]


def window_for(m: int, n: int) -> int:
    """Members iterated together: ``WINDOW``, fewer where that would put more than
    ``WINDOW_ELEMENTS`` message entries in flight."""
    return max(1, min(WINDOW, WINDOW_ELEMENTS // (m * m * n)))


Step = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
Finish = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]


def iterate_windowed(count: int, width: int, fresh: Callable[[int], np.ndarray], step: Step,
                     finish: Finish, s: LBPSettings) -> None:
    """Iterate members ``0..count-1`` ``width`` at a time, each from ``fresh`` messages,
    until it converges or reaches ``s.max_iter``; a member that leaves hands ``finish``
    its id, messages, iterations, whether it converged and its last change, and the next
    one in the queue takes its place. ``step(msg, ids)``: one iteration of the members
    ``ids``, ``(new messages, largest change per member)``. The kernels' shared driver
    (log domain here, linear in :mod:`~bt_clutter.cooccurrence.lbp_linear`)."""
    queue = list(range(count))[::-1]
    ids = np.zeros(0, dtype=np.int64)
    its = np.zeros(0, dtype=np.int64)
    msg = fresh(0)
    while queue or len(ids):
        if queue and len(ids) < width:
            add = [queue.pop() for _ in range(min(width - len(ids), len(queue)))]
            ids = np.concatenate([ids, np.asarray(add, dtype=np.int64)])
            its = np.concatenate([its, np.zeros(len(add), dtype=np.int64)])
            msg = np.concatenate([msg, fresh(len(add))])
        msg, deltas = step(msg, ids)
        its += 1
        converged = deltas < s.tol
        leave = converged | (its >= s.max_iter)
        if leave.any():
            finish(ids[leave], msg[leave], its[leave], converged[leave], deltas[leave])
            keep = ~leave
            ids, its, msg = ids[keep], its[keep], msg[keep]


def _finish(out: list[LBPResult | None], ids: np.ndarray, msg: np.ndarray, log_u: np.ndarray,
            its: np.ndarray, converged: np.ndarray, deltas: np.ndarray) -> None:
    """The leaving members' marginals, as :func:`loopy_bp` computes them."""
    belief = log_u + msg.sum(axis=1)
    belief -= belief.max(axis=2, keepdims=True)
    p = np.exp(belief)
    p /= p.sum(axis=2, keepdims=True)
    for j, k in enumerate(ids):
        out[int(k)] = LBPResult(p[j], msg[j], int(its[j]), bool(converged[j]), float(deltas[j]))
