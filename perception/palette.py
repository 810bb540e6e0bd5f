"""Classify a perceived brick against the palette and sizes known a priori.

The tables themselves (:data:`~bt_clutter.domain.duplo.COLORS`,
:data:`~bt_clutter.domain.duplo.BRICK_SIZES`) live in the neutral domain
module, shared with the simulator that paints and sizes the bricks.
"""

from __future__ import annotations

import numpy as np

from bt_clutter.domain.duplo import BRICK_SIZES, COLORS


def nearest_color(rgb: np.ndarray) -> str:
    """Name of the palette colour nearest (in chromaticity) to ``rgb`` in [0, 1]."""
    v = np.asarray(rgb, dtype=float)
    v = v / max(float(v.sum()), 1e-9)
    best, best_d = "", np.inf
    for name, ref in COLORS.items():
        r = np.asarray(ref) / sum(ref)
        d = float(np.sum((v - r) ** 2))
        if d < best_d:
            best, best_d = name, d
    return best


def size_from_length(length: float) -> str:
    """Classify a brick by its measured length along its principal axis."""
    threshold = (BRICK_SIZES["2x2"][0] + BRICK_SIZES["2x4"][0]) / 2.0
    return "2x4" if length > threshold else "2x2"
