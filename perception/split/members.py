"""Step 5 of the footprint model: every point of a cluster to the piece that holds it.

    owner = owners(points, rects, SplitParams())   # (N,) rectangle index, -1: a stray
    pieces = assign(points, rects, SplitParams())  # [Piece], empty rectangles dropped
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT
from bt_clutter.perception.split.shapes import Piece, Rect, SplitParams, outside_distance


def owners(pts: np.ndarray, rects: Sequence[Rect], prm: SplitParams) -> np.ndarray:
    """Index of the rectangle owning each point (-1: a stray), as :func:`assign` gives."""
    dist = np.stack([outside_distance(pts[:, :2], r) for r in rects], axis=1)
    fits = np.stack([(pts[:, 2] <= r.top_z + prm.top_rise)
                     & (pts[:, 2] >= r.floor_z - BRICK_HEIGHT - prm.top_rise) for r in rects], axis=1)
    cost = dist + np.where(fits, 0.0, prm.absorb)  # a height it cannot have counts as 5 mm
    # Among pieces that hold a point, the highest one sees it (it hides what is under it).
    holding = (dist <= prm.inside_tolerance) & fits
    tops = np.array([r.top_z for r in rects])
    owner = np.where(holding.any(1), np.argmax(np.where(holding, tops[None, :], -np.inf), axis=1),
                     np.argmin(cost, axis=1))
    owner[dist[np.arange(len(pts)), owner] > prm.max_assign] = -1
    return owner


def assign(pts: np.ndarray, rects: Sequence[Rect], prm: SplitParams) -> list[Piece]:
    """Every point to the piece that can hold it (footprint and height), else the nearest."""
    owner = owners(pts, rects, prm)
    pieces = []
    for k, r in enumerate(rects):
        members = np.flatnonzero(owner == k)
        if len(members) == 0:
            continue
        pieces.append(Piece(r.size, r.center, r.yaw, r.length, r.width, r.top_z, members))
    return pieces
