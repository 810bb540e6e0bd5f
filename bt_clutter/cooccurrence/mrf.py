"""The fully connected pairwise MRF of eq. 4.1 over the cells of a grid.

One variable per cell (index ``row * cols + col``, row 0 = front), states
``0..N_c``; one factor per pair of cells, ``psi(d_ij, x_i, x_j)`` with
``d_ij`` the Euclidean distance between the cell centres in cell units. The
factors are one ``(E, S, S)`` tensor (a 4x5 grid has E = 190). Since a factor
depends on the pair only through its distance band, it is stored as a few
distinct ``tables`` and a ``table_index`` per pair; message passing and
sampling use that (one small matrix product per band instead of E of them).

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> mrf = grid_mrf(ContextModel.build(["A", "B"]), 4, 5)
    >>> mrf.n_vars, mrf.n_states, mrf.factors.shape, len(mrf.tables)
    (20, 3, (190, 3, 3), 3)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from bt_clutter.cooccurrence.model import BANDS, ContextModel


@dataclass(frozen=True, eq=False)
class PairwiseMRF:
    """Variables ``0..m-1`` with ``n_states`` states and one factor per listed pair.

    ``factors[e] = tables[table_index[e]]`` is ``psi(x_i = a, x_j = b)`` for
    ``pairs[e] = (i, j)``, ``i < j``. Pairs not listed have no factor.
    """

    n_vars: int
    n_states: int
    pairs: np.ndarray  # (E, 2) int, i < j
    tables: np.ndarray  # (K, S, S) positive
    table_index: np.ndarray  # (E,) int in 0..K-1
    rows: int = 0  # grid shape when the MRF is a grid (0 otherwise)
    cols: int = 0
    distances: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (E,) cell units

    def __post_init__(self) -> None:
        s = self.n_states
        if self.pairs.ndim != 2 or self.pairs.shape[1] != 2:
            raise ValueError("pairs must be an (E, 2) array")
        if len(self.pairs) and not np.all(self.pairs[:, 0] < self.pairs[:, 1]):
            raise ValueError("pairs must be ordered i < j")
        if self.tables.ndim != 3 or self.tables.shape[1:] != (s, s):
            raise ValueError("tables must be (K, S, S)")
        if np.any(self.tables <= 0) or not np.all(np.isfinite(self.tables)):
            raise ValueError("factor potentials must be positive and finite")
        if self.table_index.shape != (len(self.pairs),):
            raise ValueError("table_index must have one entry per pair")

    @classmethod
    def from_factors(cls, n_vars: int, pairs: np.ndarray, factors: np.ndarray) -> PairwiseMRF:
        """An MRF with one table per pair (any factors, e.g. for tests)."""
        factors = np.asarray(factors, dtype=float)
        return cls(n_vars, factors.shape[1], np.asarray(pairs, dtype=np.int64), factors,
                   np.arange(len(factors)))

    @property
    def factors(self) -> np.ndarray:
        """The ``(E, S, S)`` factor tensor."""
        return self.tables[self.table_index]

    @cached_property
    def directed(self) -> tuple[np.ndarray, np.ndarray]:
        """``(tables, index)`` for ordered pairs: ``tables[index[i, j]][a, b] = psi_ij(a, b)``.

        Holds the tables, the transposes of the asymmetric ones (for ``i > j``) and a
        table of ones (the diagonal and unlisted pairs: no factor)."""
        k, s = len(self.tables), self.n_states
        transposed = np.arange(k)
        extra: list[np.ndarray] = []
        for t in range(k):
            if not np.array_equal(self.tables[t], self.tables[t].T):
                transposed[t] = k + len(extra)
                extra.append(self.tables[t].T)
        tables = np.concatenate([self.tables, np.array(extra).reshape(-1, s, s),
                                 np.ones((1, s, s))])
        index = np.full((self.n_vars, self.n_vars), len(tables) - 1, dtype=np.int64)
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        index[i, j] = self.table_index
        index[j, i] = transposed[self.table_index]
        return tables, index

    @cached_property
    def dense(self) -> np.ndarray:
        """``psi[i, j, a, b]`` for every ordered pair; ones where there is no factor."""
        tables, index = self.directed
        return tables[index]

    @cached_property
    def dense_log(self) -> np.ndarray:
        return np.log(self.dense)

    def log_score(self, x: np.ndarray) -> np.ndarray:
        """Unnormalised log-probability of joint states ``x`` (shape (..., m))."""
        x = np.asarray(x)
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        logt = np.log(self.tables)
        return logt[self.table_index, x[..., i], x[..., j]].sum(axis=-1)


def grid_distances(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """All cell pairs (i < j) of a grid and their centre distances (cell units)."""
    m = rows * cols
    i, j = np.triu_indices(m, k=1)
    ri, ci = np.divmod(i, cols)
    rj, cj = np.divmod(j, cols)
    return np.stack([i, j], axis=1).astype(np.int64), np.hypot(ri - rj, ci - cj)


def grid_mrf(model: ContextModel, rows: int, cols: int) -> PairwiseMRF:
    """The eq. 4.1 MRF of ``model`` on a ``rows x cols`` grid."""
    if rows < 1 or cols < 1:
        raise ValueError(f"grid must be at least 1x1, got {rows}x{cols}")
    pairs, dist = grid_distances(rows, cols)
    tables = np.stack([model.pair_table(b) for b in BANDS])
    index = np.array([BANDS.index(model.band(float(d))) for d in dist], dtype=np.int64)
    return PairwiseMRF(rows * cols, model.n_states, pairs, tables, index, rows, cols, dist)
