"""The co-occurrence prior of thesis section 4.3.1: categories, groups, potential levels.

A :class:`ContextModel` says how likely two cells' contents are to appear
together, as a function of the two categories and the distance between the
cells, ``psi(d, c_i, c_j)`` (eq. 4.1's factor). Each pair of object categories
is *same*, *correlated* (in one group) or *uncorrelated*; each pair of cells is
*near*, *medium* or *far* apart. The thesis' qualitative table (4.3.1) picks one
of three levels (high / medium / low) per relation and distance band:

=========  ======  ==========  ============
band       same    correlated  uncorrelated
=========  ======  ==========  ============
near       high    medium      low
medium     medium  high        medium
far        low     medium      high
=========  ======  ==========  ============

The thesis gives no values; the shipped context (``trees/contexts/default.yaml``)
uses 2 / 1 / 0.5, which are *designed potentials*, a synthetic prior, as in the
thesis' own simulations. ``trees/contexts/thesis-levels.yaml`` ships 4 / 1 / 0.25,
which clusters the worlds more and puts loopy BP further from exact inference;
both are measured in one table, ``docs/contextual-accuracy.md``.

Free cells (state 0) get their own, distance-independent potentials: one value
for a free/free pair and one for a free/object pair. They set how many cells
are occupied without favouring any category, so all context lives in the
object/object table: with 2 / 1 / 0.5, free/free = free/object = 1.3 gives
about 15 objects on a 4x5 grid (Gibbs, 30 chains), the thesis' 14-16.

States of a cell variable: ``0`` free, ``k`` (1..N_c) the k-th category.

    >>> m = ContextModel.build(["A", "B", "C"], groups=[["A", "B"]])
    >>> m.relation(0, 1), m.relation(0, 2), m.relation(1, 1)
    ('correlated', 'uncorrelated', 'same')
    >>> float(m.pair_table("near")[1, 1]), float(m.pair_table("far")[1, 1])
    (2.0, 0.5)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

BANDS: tuple[str, ...] = ("near", "medium", "far")
RELATIONS: tuple[str, ...] = ("same", "correlated", "uncorrelated")
LEVELS: tuple[str, ...] = ("high", "medium", "low")

# Thesis 4.3.1, band -> relation -> level.
THESIS_TABLE: Mapping[str, Mapping[str, str]] = {
    "near": {"same": "high", "correlated": "medium", "uncorrelated": "low"},
    "medium": {"same": "medium", "correlated": "high", "uncorrelated": "medium"},
    "far": {"same": "low", "correlated": "medium", "uncorrelated": "high"},
}
DEFAULT_LEVELS: Mapping[str, float] = {"high": 2.0, "medium": 1.0, "low": 0.5}
DEFAULT_BANDS: tuple[float, float] = (1.5, 3.0)  # near: d <= 1.5 cells, medium: d <= 3


@dataclass(frozen=True)
class ContextModel:
    """Categories, correlated groups, potential levels, distance bands, free potentials."""

    categories: tuple[str, ...]
    groups: tuple[tuple[int, ...], ...] = ()  # category indices (0-based) per group
    levels: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_LEVELS))
    bands: tuple[float, float] = DEFAULT_BANDS  # upper distance of near, of medium (cells)
    table: Mapping[str, Mapping[str, str]] = field(default_factory=lambda: THESIS_TABLE)
    free_free: float = 1.3
    free_object: float = 1.3
    objects: tuple[tuple[str, ...], ...] = ()  # object names per category (may be empty)
    name: str = "context"
    prior: str = "designed potentials (synthetic)"

    def __post_init__(self) -> None:
        n = len(self.categories)
        if n < 1:
            raise ValueError("a context needs at least one category")
        if len(set(self.categories)) != n:
            raise ValueError("category names must be unique")
        seen: set[int] = set()
        for g in self.groups:
            for k in g:
                if not 0 <= k < n:
                    raise ValueError(f"group member {k} is not a category index")
                if k in seen:
                    raise ValueError(f"category {self.categories[k]!r} is in two groups")
                seen.add(k)
        for name in LEVELS:
            if not self.levels.get(name, 0) > 0:
                raise ValueError(f"level {name!r} must be a positive number")
        if not 0 < self.bands[0] <= self.bands[1]:
            raise ValueError(f"bands must satisfy 0 < near <= medium, got {self.bands}")
        if not (self.free_free > 0 and self.free_object > 0):
            raise ValueError("free potentials must be positive")
        if self.objects and len(self.objects) != n:
            raise ValueError("objects: one list of names per category")

    @classmethod
    def build(cls, categories: Sequence[str], groups: Sequence[Sequence[str]] = (),
              **kwargs: object) -> ContextModel:
        """A model from category names and groups given by name."""
        index = {c: i for i, c in enumerate(categories)}
        return cls(tuple(categories), tuple(tuple(index[c] for c in g) for g in groups),
                   **kwargs)  # type: ignore[arg-type]

    @property
    def n_categories(self) -> int:
        return len(self.categories)

    @property
    def n_states(self) -> int:
        return len(self.categories) + 1

    def state_of(self, category: str) -> int:
        """The cell-variable state (1..N_c) of a category name."""
        try:
            return self.categories.index(category) + 1
        except ValueError:
            raise KeyError(f"unknown category {category!r}") from None

    def category_of(self, state: int) -> str:
        if not 1 <= state <= self.n_categories:
            raise KeyError(f"state {state} is not a category")
        return self.categories[state - 1]

    def group_of(self, k: int) -> int | None:
        for gi, g in enumerate(self.groups):
            if k in g:
                return gi
        return None

    def relation(self, a: int, b: int) -> str:
        """Relation of categories ``a`` and ``b`` (0-based indices)."""
        if a == b:
            return "same"
        ga = self.group_of(a)
        return "correlated" if ga is not None and ga == self.group_of(b) else "uncorrelated"

    def band(self, distance: float) -> str:
        if distance <= self.bands[0]:
            return "near"
        return "medium" if distance <= self.bands[1] else "far"

    def pair_table(self, band: str) -> np.ndarray:
        """``psi`` of one distance band as an (S, S) array over cell states."""
        s = self.n_states
        t = np.empty((s, s), dtype=float)
        t[0, 0] = self.free_free
        t[0, 1:] = self.free_object
        t[1:, 0] = self.free_object
        row = self.table[band]
        for a in range(self.n_categories):
            for b in range(self.n_categories):
                t[a + 1, b + 1] = self.levels[row[self.relation(a, b)]]
        return t

    def potential(self, distance: float, a: int, b: int) -> float:
        """``psi(d, x_a, x_b)`` for cell states ``a``, ``b`` (0 = free)."""
        return float(self.pair_table(self.band(distance))[a, b])
