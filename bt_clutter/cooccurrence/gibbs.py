"""Single-site Gibbs sampling of worlds from the MRF of eq. 4.1 (thesis 4.5).

One sweep visits every cell in a random order and redraws its state from its
conditional given all the others, ``P(x_i | x_-i) ∝ u_i(x_i) prod_j psi_ij(x_i, x_j)``.
The conditional's log-field of every cell is kept up to date incrementally (one
``(m, S)`` update per changed cell), so a sweep costs ``O(m^2 S)``.

Under strong potentials single-site Gibbs mixes slowly (hundreds of sweeps per
independent sample even on 2x2), so :func:`sample_world` draws each world from
its *own* chain: a seeded random start, ``burn_in`` sweeps, then further
sweeps (``thin`` at a time) until the state satisfies ``accept`` — the
experiments' object-count constraint, e.g. "exactly 15 objects and a hidden
object at depth 2" — or ``max_sweeps`` is exhausted (then ``None``).

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.cooccurrence.mrf import grid_mrf
    >>> mrf = grid_mrf(ContextModel.build(["A", "B"]), 2, 3)
    >>> x = sample_world(mrf, np.random.default_rng(0), burn_in=20)
    >>> x.shape
    (6,)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from bt_clutter.cooccurrence.mrf import PairwiseMRF


class GibbsChain:
    """One Markov chain over joint states of ``mrf`` (optionally under evidence)."""

    def __init__(self, mrf: PairwiseMRF, rng: np.random.Generator,
                 init: np.ndarray | None = None, allowed: np.ndarray | None = None) -> None:
        self.mrf = mrf
        self.rng = rng
        m, n = mrf.n_vars, mrf.n_states
        self.allowed = (np.ones((m, n), dtype=bool) if allowed is None
                        else np.asarray(allowed, dtype=bool))
        with np.errstate(divide="ignore"):
            self.log_u = np.log(self.allowed.astype(float))
        if init is None:
            # random start among the allowed states of each cell
            init = np.array([rng.choice(np.flatnonzero(self.allowed[i])) for i in range(m)])
        self.x = np.asarray(init, dtype=np.int64).copy()
        self.logpsi = mrf.dense_log  # (m, m, S, S); diagonal is log 1 = 0
        idx = np.arange(m)
        # field[i, s] = sum_j log psi_ij(s, x_j)
        self.field = self.logpsi[idx[:, None], idx[None, :], :, self.x[None, :]].sum(axis=1)
        self.sweeps = 0

    def sweep(self, n: int = 1) -> np.ndarray:
        m = self.mrf.n_vars
        for _ in range(n):
            order = self.rng.permutation(m)
            uniforms = self.rng.random(m)
            for i, u in zip(order, uniforms, strict=True):
                logits = self.field[i] + self.log_u[i]
                p = np.exp(logits - logits.max())
                cdf = np.cumsum(p)
                s = int(np.searchsorted(cdf, u * cdf[-1], side="right"))
                s = min(s, len(p) - 1)
                old = self.x[i]
                if s != old:
                    self.field += self.logpsi[:, i, :, s] - self.logpsi[:, i, :, old]
                    self.x[i] = s
            self.sweeps += 1
        return self.x.copy()

    def samples(self, n: int, burn_in: int, thin: int = 1) -> np.ndarray:
        """``n`` states, ``thin`` sweeps apart, after ``burn_in`` sweeps."""
        self.sweep(burn_in)
        return np.stack([self.sweep(thin) for _ in range(n)]) if n else \
            np.zeros((0, self.mrf.n_vars), dtype=np.int64)


def sample_world(mrf: PairwiseMRF, rng: np.random.Generator, *, burn_in: int = 200,
                 thin: int = 5, accept: Callable[[np.ndarray], bool] | None = None,
                 max_sweeps: int = 5000, allowed: np.ndarray | None = None) -> np.ndarray | None:
    """One world from its own chain: the first state after ``burn_in`` that ``accept`` s."""
    chain = GibbsChain(mrf, rng, allowed=allowed)
    x = chain.sweep(burn_in)
    while accept is not None and not accept(x):
        if chain.sweeps >= max_sweeps:
            return None
        x = chain.sweep(thin)
    return x


def gibbs_marginals(mrf: PairwiseMRF, allowed: np.ndarray | None, rng: np.random.Generator, *,
                    chains: int = 32, burn_in: int = 100, sweeps: int = 300
                    ) -> tuple[np.ndarray, float]:
    """Marginals by ``chains`` Gibbs chains run side by side: ``(marginals, spread)``.

    Each chain starts from a random allowed state; after ``burn_in`` sweeps every
    site update adds the cell's full conditional ``P(x_i | x_-i)`` to its chain's
    estimate (Rao-Blackwellised: lower variance than counting states) for
    ``sweeps`` sweeps. ``spread`` is the largest standard error of a marginal
    between the chains' estimates (independent chains), so a caller can say how
    sure the estimate is. The work is fixed (``chains x (burn_in + sweeps)``
    sweeps): the result depends on ``rng`` only, never on wall time."""
    m, n = mrf.n_vars, mrf.n_states
    mask = np.ones((m, n), dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)
    if not mask.any(axis=1).all():
        raise ValueError("evidence leaves a variable no state")
    with np.errstate(divide="ignore"):
        log_u = np.log(mask.astype(float))
    logpsi = mrf.dense_log  # (m, m, S, S): logpsi[j, i, a, b] = log psi_ji(a, b)
    # random allowed start of every chain
    noise = np.where(mask[None], rng.random((chains, m, n)), -1.0)
    x = noise.argmax(axis=2)  # (K, m)
    idx = np.arange(m)
    field = logpsi[idx[None, :, None], idx[None, None, :], :, x[:, None, :]].sum(axis=2)  # (K,m,S)
    acc = np.zeros((chains, m, n))
    for sweep in range(burn_in + sweeps):
        order = rng.permutation(m)
        gumbel = rng.gumbel(size=(m, chains, n))
        for i, g in zip(order, gumbel, strict=True):
            logits = field[:, i, :] + log_u[i]
            s = (logits + g).argmax(axis=1)  # a draw from the conditional (Gumbel-max)
            if sweep >= burn_in:
                p = np.exp(logits - logits.max(axis=1, keepdims=True))
                acc[:, i, :] += p / p.sum(axis=1, keepdims=True)
            col = logpsi[:, i]  # (m, S, S): col[j, a, b]
            field += (col[:, :, s] - col[:, :, x[:, i]]).transpose(2, 0, 1)
            x[:, i] = s
    per_chain = acc / max(1, sweeps)
    marginals = per_chain.mean(axis=0)
    marginals /= marginals.sum(axis=1, keepdims=True)
    spread = float(per_chain.std(axis=0, ddof=1).max() / np.sqrt(chains)) if chains > 1 else 0.0
    return marginals, spread
