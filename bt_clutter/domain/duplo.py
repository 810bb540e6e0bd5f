"""The bricks of the sorting task, known a priori: palette, Duplo dimensions, scene specs.

The simulator paints bricks in :data:`COLORS` and sizes them by
:data:`BRICK_SIZES`; perception classifies what it sees against the same
tables (as the robot knows the bins' labels); scene files and generators
describe a scene as a list of :class:`BrickSpec`.

    >>> BrickSpec("2x4", "red", 0.5, 0.0, BRICK_HEIGHT / 2).size
    '2x4'
"""

from __future__ import annotations

from dataclasses import dataclass

# name -> RGB in [0, 1]; saturated and far apart so rendered shading keeps them separable.
COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.10, 0.10),
    "green": (0.10, 0.65, 0.15),
    "blue": (0.10, 0.25, 0.85),
    "yellow": (0.95, 0.85, 0.10),
}

# Duplo footprints, metres: (length, width, height), studs not modelled. Duplo is
# twice the LEGO System module: 16 mm stud pitch, so a 2x2 is 31.8 mm square (two
# pitches less the 0.2 mm play) and a 2x4 is 63.6 mm long; the body is 19.2 mm
# tall (twice a LEGO brick's 9.6 mm).
BRICK_SIZES: dict[str, tuple[float, float, float]] = {
    "2x2": (0.0318, 0.0318, 0.0192),
    "2x4": (0.0636, 0.0318, 0.0192),
}

# Every brick is this tall, metres.
BRICK_HEIGHT = BRICK_SIZES["2x2"][2]
# The narrower side of every brick, metres: what a single grasp closes on.
BRICK_WIDTH = min(min(length, width) for length, width, _ in BRICK_SIZES.values())


@dataclass(frozen=True)
class BrickSpec:
    """One brick of a scene: size class, colour name and pose of its centre."""

    size: str  # key of BRICK_SIZES
    color: str  # key of COLORS
    x: float
    y: float
    z: float  # centre height above the table top, metres
    yaw: float = 0.0  # radians about Z
    line: int | None = None  # where it came from in a scene file (for errors)
    col: int | None = None
