"""The brick colours and sizes known a priori (like the bins' labels).

The simulator paints bricks with these colours and perception classifies a
brick's mean colour to the nearest one; the sizes are the Duplo footprints.
"""

from __future__ import annotations

import numpy as np

# name -> RGB in [0, 1]; saturated and far apart so rendered shading keeps them separable.
COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.10, 0.10),
    "green": (0.10, 0.65, 0.15),
    "blue": (0.10, 0.25, 0.85),
    "yellow": (0.95, 0.85, 0.10),
}

# Duplo brick footprints, metres: (length, width, height). 2x2 and 2x4 studs.
BRICK_SIZES: dict[str, tuple[float, float, float]] = {
    "2x2": (0.0318, 0.0318, 0.0192),
    "2x4": (0.0636, 0.0318, 0.0192),
}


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
