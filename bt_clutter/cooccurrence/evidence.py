"""Evidence of eq. 4.6 on the cell variables: known states and cells known occupied.

* ``known``: cells whose original state is known — free (state 0, a cell seen
  empty) or an object of a known category (the set K of eq. 4.6);
* ``occupied``: cells known to have held an object whose category is unknown
  (the set O, ``X_j != 0``).

Evidence is hard: it becomes a 0/1 mask of allowed states per variable that
inference multiplies in as a unary factor.

    >>> e = Evidence().with_state(0, 2).with_occupied(1).with_state(3, 0)
    >>> e.allowed(4, 3).astype(int).tolist()
    [[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 0]]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Evidence:
    known: Mapping[int, int] = field(default_factory=dict)  # cell -> state (0 = free)
    occupied: frozenset[int] = frozenset()  # cells with X != 0, category unknown

    def with_state(self, cell: int, state: int) -> Evidence:
        known = dict(self.known)
        known[cell] = state
        return Evidence(known, self.occupied - {cell})

    def with_occupied(self, cell: int) -> Evidence:
        if cell in self.known:
            if self.known[cell] == 0:
                raise ValueError(f"cell {cell} is known free, cannot be occupied")
            return self
        return Evidence(self.known, self.occupied | {cell})

    def allowed(self, n_vars: int, n_states: int) -> np.ndarray:
        """(n_vars, n_states) bool mask of the states each variable may take."""
        mask = np.ones((n_vars, n_states), dtype=bool)
        for cell, state in self.known.items():
            if not 0 <= state < n_states:
                raise ValueError(f"state {state} of cell {cell} outside 0..{n_states - 1}")
            mask[cell] = False
            mask[cell, state] = True
        for cell in self.occupied:
            mask[cell, 0] = False
        return mask

    def key(self) -> tuple[tuple[tuple[int, int], ...], tuple[int, ...]]:
        """A hashable identity (for caching inference results)."""
        return tuple(sorted(self.known.items())), tuple(sorted(self.occupied))
