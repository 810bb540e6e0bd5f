"""A whole region: each colour's points split into bricks, with a cache for still bricks.

    seg = segment_region(points, colors, components, names, fallback, table, cache=cache)
    seg.labels, seg.pieces   # brick label per point; the piece behind each split label
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT
from bt_clutter.perception.bricks import min_area_rect_yaw
from bt_clutter.perception.regions import radius_components
from bt_clutter.perception.split.cluster import split_cluster
from bt_clutter.perception.split.shapes import SHAPES, Piece, SplitParams, rotate
from bt_clutter.perception.table import passthrough


@dataclass(frozen=True)
class Segmentation:
    """Bricks of one region: a label per point (-1: none) and the piece behind each label
    when the footprint model split its colour (absent: one brick, measured as is)."""

    labels: np.ndarray
    pieces: dict[int, Piece]


def _fits_one_footprint(xy: np.ndarray, z: np.ndarray, tolerance: float) -> bool:
    """A single blob no larger than a 2x4, in one layer: one brick, nothing to split."""
    if len(xy) < 3 or float(z.max() - z.min()) > BRICK_HEIGHT + tolerance:
        return False
    uv = rotate(xy, min_area_rect_yaw(xy))
    size = np.sort(uv.max(0) - uv.min(0))[::-1]
    length, width = max(s[1] for s in SHAPES), max(s[2] for s in SHAPES)
    return bool(size[0] <= length + tolerance and size[1] <= width + tolerance)


# Point sets that differ by less than this everywhere are the same still bricks (m):
# resting bricks settle by a few hundredths of a millimetre between observations.
CACHE_TOLERANCE = 0.001


def _cached(cache: dict[Any, list[tuple[np.ndarray, list[Piece]]]], color: str,
            points: np.ndarray) -> list[Piece] | None:
    for seen, pieces in cache.get((color, len(points)), []):
        if float(np.abs(seen - points).max()) < CACHE_TOLERANCE:
            return pieces
    return None


def segment_region(points: np.ndarray, colors: np.ndarray, components: np.ndarray,
                   color_names: Sequence[str], fallback: np.ndarray, table: np.ndarray,
                   params: SplitParams | None = None,
                   cache: dict[Any, Any] | None = None) -> Segmentation:
    """Split a region's colour components into bricks with the footprint model.

    ``components``: colour-cluster label per point, however small (-1: none);
    ``color_names``: the palette colour of each component; ``fallback``: the
    colour clustering's own brick labels, kept for a colour nothing fits;
    ``table``: table points around the region (the model's free space).
    ``cache`` remembers the pieces of each colour's point set: a set within
    :data:`CACHE_TOLERANCE` of one seen before (still bricks) reuses them.
    """
    prm = params or SplitParams()
    labels = np.full(len(points), -1, dtype=np.int64)
    pieces: dict[int, Piece] = {}
    nxt = 0
    groups: list[tuple[str, np.ndarray]] = []
    for color in sorted(set(color_names)):
        comps = [c for c, name in enumerate(color_names) if name == color]
        idx = np.flatnonzero(np.isin(components, comps))
        if len(idx) == 0:
            continue
        if prm.group_link <= 0:
            groups.append((color, idx))
            continue
        # Same-coloured blobs farther apart than ``group_link`` are split separately.
        link = radius_components(points[idx, :2], prm.group_link)
        groups += [(color, idx[link == g]) for g in range(int(link.max()) + 1)]
    for color, idx in groups:
        comps = np.unique(components[idx]).tolist()
        cpts = points[idx]
        if _fits_one_footprint(cpts[:, :2], cpts[:, 2], 2 * prm.top_rise):
            labels[idx] = nxt
            nxt += 1
            continue
        found = _cached(cache, color, cpts) if cache is not None else None
        if found is None:
            lo, hi = cpts[:, :2].min(0) - 0.07, cpts[:, :2].max(0) + 0.07
            others = np.ones(len(points), dtype=bool)
            others[idx] = False
            near = passthrough(table, lo, hi)
            found = split_cluster(cpts, np.concatenate([points[others], table[near]]), prm)
            if cache is not None:
                cache.setdefault((color, len(cpts)), []).append((cpts.copy(), found))
        if not found:  # nothing fits (an odd shape): keep the colour clusters as they are
            for c in np.unique(fallback[idx]):
                if c >= 0:
                    labels[idx[fallback[idx] == c]] = nxt
                    nxt += 1
            continue
        for piece in found:
            labels[idx[piece.members]] = nxt
            if len(found) > 1:
                pieces[nxt] = piece
            nxt += 1
    return Segmentation(labels, pieces)
