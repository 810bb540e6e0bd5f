"""Brick identities across observations: the same brick keeps its id while it stays.

Each belief is built from one frame, so ids would be per belief. Tracking
renumbers a new belief's bricks after the previous one: a new brick takes the
id of the previous brick of the same colour and size class nearest to it
(within ``gate`` metres), each previous id used at most once (an optimal
assignment, scipy's ``linear_sum_assignment``, so two close bricks do not swap
greedily); bricks without a match get fresh ids, never reused::

    ids = match_ids(previous.bricks, new.bricks, next_id=previous.next_id)

Colour is what perception gets right every time; size can flip while a brick is
half hidden, so a size change may still match, at a cost (``size_penalty``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from bt_clutter.beliefs.table import Brick

# A brick moved farther than this between two observations is another brick (m):
# a spread drags its brick 5 cm along each axis, 7 cm diagonally.
GATE = 0.08
# Metres added to the distance when the size class differs (half hidden bricks).
SIZE_PENALTY = 0.03


@dataclass(frozen=True)
class Matching:
    """New id per new brick (in order) and the next unused id."""

    ids: list[int]
    next_id: int


def match_ids(previous: Sequence[Brick], current: Sequence[Brick], next_id: int = 0, *,
              gate: float = GATE, size_penalty: float = SIZE_PENALTY) -> Matching:
    """Ids for ``current`` bricks that follow ``previous`` ones (see the module docstring)."""
    next_id = max([next_id, *[b.id + 1 for b in previous]])
    ids = [-1] * len(current)
    if previous and current:
        a = np.array([np.asarray(b.centroid, float)[:2] for b in previous])
        b = np.array([np.asarray(c.centroid, float)[:2] for c in current])
        cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
        same_color = np.array([[p.color == c.color for c in current] for p in previous])
        other_size = np.array([[p.size != c.size for c in current] for p in previous])
        cost = cost + size_penalty * other_size
        allowed = same_color & (cost <= gate)
        big = 1e6
        rows, cols = linear_sum_assignment(np.where(allowed, cost, big))
        for r, c in zip(rows, cols, strict=True):
            if allowed[r, c]:
                ids[c] = previous[r].id
    for i, v in enumerate(ids):
        if v < 0:
            ids[i] = next_id
            next_id += 1
    return Matching(ids, next_id)
