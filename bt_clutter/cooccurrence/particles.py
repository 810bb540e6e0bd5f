"""Joint states of the MRF drawn by Gibbs sampling, as a particle belief (the POMCP planner).

:func:`gibbs_states` runs ``n`` single-site Gibbs chains side by side (the sweep of
:class:`~bt_clutter.cooccurrence.gibbs.GibbsChain`, vectorised over chains like
:func:`~bt_clutter.cooccurrence.gibbs.gibbs_marginals`) from random allowed starts
and returns each chain's state after ``burn_in`` sweeps: ``n`` samples of the
cells' original contents given the evidence. The work is fixed (``n x burn_in``
site updates), so the result depends on ``rng`` only.

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.cooccurrence.mrf import grid_mrf
    >>> mrf = grid_mrf(ContextModel.build(["A", "B"]), 2, 3)
    >>> x = gibbs_states(mrf, None, np.random.default_rng(0), 8, burn_in=10)
    >>> x.shape
    (8, 6)
"""

from __future__ import annotations

import numpy as np

from bt_clutter.cooccurrence.mrf import PairwiseMRF


def gibbs_states(mrf: PairwiseMRF, allowed: np.ndarray | None, rng: np.random.Generator,
                 n: int, *, burn_in: int = 30) -> np.ndarray:
    """``(n, m)`` joint states, one per chain, after ``burn_in`` sweeps (Gumbel-max draws)."""
    m, s = mrf.n_vars, mrf.n_states
    mask = np.ones((m, s), dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)
    if not mask.any(axis=1).all():
        raise ValueError("evidence leaves a variable no state")
    if n <= 0:
        return np.zeros((0, m), dtype=np.int64)
    with np.errstate(divide="ignore"):
        log_u = np.log(mask.astype(float))
    logpsi = mrf.dense_log  # (m, m, S, S): logpsi[j, i, a, b] = log psi_ji(a, b)
    x = np.where(mask[None], rng.random((n, m, s)), -1.0).argmax(axis=2)  # (n, m)
    idx = np.arange(m)
    field = logpsi[idx[None, :, None], idx[None, None, :], :, x[:, None, :]].sum(axis=2)
    free = [i for i in range(m) if mask[i].sum() > 1]  # cells the evidence leaves open
    for _ in range(burn_in):
        order = rng.permutation(len(free))
        gumbel = rng.gumbel(size=(len(free), n, s))
        for k, g in zip(order, gumbel, strict=True):
            i = free[k]
            new = (field[:, i, :] + log_u[i] + g).argmax(axis=1)
            col = logpsi[:, i]  # (m, S, S)
            field += (col[:, :, new] - col[:, :, x[:, i]]).transpose(2, 0, 1)
            x[:, i] = new
    return x
