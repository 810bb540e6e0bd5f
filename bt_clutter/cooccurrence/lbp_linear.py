"""Batched loopy BP in the linear domain: the solver's kernel for a decision's solves.

Why: profiled on a 6x8 decision that weighs moves (48 cells, 2,304 directed
messages of 6 states), an iteration of the log-domain kernel
(:mod:`~bt_clutter.cooccurrence.lbp_batch`) spends 55 % of its time in one
exponential and one logarithm per message entry (about 6 ns each on this
machine's numpy, against 0.4 ns for a division) and 17 % in a matrix product
against every distance band's table, of which it keeps one. Here messages are
positive numbers normalised to 1 at state 0 (the log kernel's "log-message of
state 0 is 0"), and one iteration is::

    belief_j     = u_j * prod_k msg[k, j]                 (scaled to max 1)
    cavity[i, j] = belief_i / msg[j, i]
    msg'[i, j]   = psi_ij^T cavity[i, j] / (psi_ij^T cavity[i, j])[0]
    msg          = (1 - damping) * msg' + damping * msg

with the messages stored grouped by their band's table, so each band is one
contiguous matrix product. No transcendental function per message: the
stopping test, "the largest change of a log-message is below ``tol``", is the
log of the largest and smallest ratio ``new / old``.

**What differs from the log-domain kernel.** The update and its fixed points
are the same (damping never moves a fixed point); the damping is arithmetic
on the normalised messages where the log kernel's is geometric. The two agree
to first order near a fixed point, so they take the same iterations (23.5
against 23.6 per solve on a 6x8 search's 248 solves) and stop at marginals
that differ by about the stopping tolerance (median 2e-6, 95 % under 3e-5 in
a marginal). Where the evidence admits several fixed points, the two paths
from the uniform start can reach different ones (1 of those 248 solves, a
marginal apart by 1.0). Whether decisions change is measured over whole
searches against the old path (``bt-clutter bench contextual --same-decisions``;
``docs/benchmarks.md``). The solo solver and the fallbacks (damped retries,
Gibbs) stay log-domain.

Tried and dropped (CPU time on a 6x8 search's 248 solves): float32 throughout
(1.6x slower than float64 here, not examined further), buffers allocated
once per batch instead of numpy's temporaries (no faster), windows of 1, 2 and 8 members (4 was fastest, as in the log
kernel).

Products of ``m - 1`` messages stay in floating-point range while the bound of
a message entry (the largest ratio ``psi(a, b) / psi(a, 0)``) raised to ``m - 1``
does (:func:`fits`: up to about 300 cells with the thesis' 4/1/0.25 potentials,
600 with the default 2/1/0.5); the solver uses the log kernel beyond.
"""

from __future__ import annotations

import weakref

import numpy as np

from bt_clutter.cooccurrence.lbp import LBPResult, LBPSettings, loopy_bp
from bt_clutter.cooccurrence.lbp_batch import checked_masks, iterate_windowed, window_for
from bt_clutter.cooccurrence.mrf import PairwiseMRF

LOG_RANGE = 600.0  # of float64's 709: the largest log of a belief product allowed


class Layout:
    """The directed messages of an MRF in table order: position ``p`` holds the message
    ``src[p] -> dst[p]`` (flat index ``order[p]`` of the dense ``(m, m)`` layout); each
    table's messages form one block, and the diagonal (no message, fixed at 1) is last."""

    def __init__(self, mrf: PairwiseMRF) -> None:
        tables, index = mrf.directed
        m = mrf.n_vars
        src, dst = np.divmod(np.arange(m * m), m)
        band = index.ravel().copy()
        diagonal = src == dst
        band[diagonal] = len(tables)
        order = np.argsort(band, kind="stable")
        self.inverse = np.argsort(order)  # dense flat index -> position
        self.src = src[order]
        self.reverse = self.inverse[(dst * m + src)[order]]  # position of dst -> src
        ordered = band[order]
        self.blocks = [(int(np.searchsorted(ordered, k)),
                        int(np.searchsorted(ordered, k, side="right")), tables[k])
                       for k in range(len(tables)) if (ordered == k).any()]
        self.messages = int((~diagonal).sum())  # positions before the diagonal block
        self.m, self.n = m, mrf.n_states


_LAYOUTS: weakref.WeakKeyDictionary[PairwiseMRF, Layout] = weakref.WeakKeyDictionary()


def _layout(mrf: PairwiseMRF) -> Layout:
    layout = _LAYOUTS.get(mrf)
    if layout is None:
        layout = _LAYOUTS[mrf] = Layout(mrf)
    return layout


def fits(mrf: PairwiseMRF) -> bool:
    """Whether a belief (a product of ``m - 1`` normalised messages) stays in float64's
    range: entry ``b`` of a message is a weighted mean of ``psi(a, b) / psi(a, 0)``."""
    tables, _ = mrf.directed
    ratio = tables / tables[:, :, :1]
    ratio = float(np.maximum(ratio, 1.0 / ratio).max())
    return (mrf.n_vars - 1) * np.log(ratio) < LOG_RANGE


def _step(layout: Layout, msg: np.ndarray, u: np.ndarray, damping: float
          ) -> tuple[np.ndarray, np.ndarray]:
    """One damped flooding iteration of every member (``msg``: (b, m * m, S) in
    :class:`Layout` order): ``(new messages, largest change of a log-message)``."""
    b, m, n, k = len(msg), layout.m, layout.n, layout.messages
    dense = msg.take(layout.inverse, axis=1).reshape(b, m, m, n)
    belief = u * dense.prod(axis=1)  # (b, m, S)
    belief /= belief.max(axis=2, keepdims=True)
    cavity = belief.take(layout.src[:k], axis=1)
    cavity /= msg.take(layout.reverse[:k], axis=1)
    new = np.empty_like(msg)
    for start, stop, table in layout.blocks:
        np.matmul(cavity[:, start:stop], table, out=new[:, start:stop])
    new[:, k:] = 1.0
    new /= new[..., :1]
    if damping:
        new *= 1.0 - damping
        new += damping * msg
    ratio = (new / msg).reshape(b, -1)
    deltas = np.maximum(np.log(ratio.max(axis=1)), -np.log(ratio.min(axis=1)))
    return new, deltas


def loopy_bp_linear_batch(mrf: PairwiseMRF, allowed: np.ndarray,
                          settings: LBPSettings | None = None,
                          window: int | None = None) -> list[LBPResult]:
    """Loopy BP of each mask ``allowed[k]`` (shape ``(B, m, S)``) from uniform messages,
    in the linear domain; ``window`` as in :func:`~bt_clutter.cooccurrence.lbp_batch.loopy_bp_batch`.
    The results' ``messages`` are log-messages, as :func:`loopy_bp` returns them."""
    s = settings or LBPSettings()
    m, n = mrf.n_vars, mrf.n_states
    allowed = checked_masks(mrf, allowed)
    if m == 1:
        return [loopy_bp(mrf, a, s) for a in allowed]
    if not fits(mrf):
        raise ValueError(f"a {m}-variable belief product may leave float64's range: "
                         "use loopy_bp_batch")
    layout = _layout(mrf)
    u_all = allowed.astype(float)
    out: list[LBPResult | None] = [None] * len(allowed)

    def finish(ids: np.ndarray, msg: np.ndarray, its: np.ndarray, converged: np.ndarray,
               deltas: np.ndarray) -> None:
        dense = msg.take(layout.inverse, axis=1).reshape(-1, m, m, n)
        p = u_all[ids] * dense.prod(axis=1)
        p /= p.sum(axis=2, keepdims=True)
        for j, key in enumerate(ids):
            out[int(key)] = LBPResult(p[j], np.log(dense[j]), int(its[j]), bool(converged[j]),
                                      float(deltas[j]))

    iterate_windowed(len(allowed), window or window_for(m, n),
                     lambda k: np.ones((k, m * m, n)),
                     lambda msg, ids: _step(layout, msg, u_all[ids], s.damping), finish, s)
    return [r for r in out if r is not None]
