"""Fixed geometry of the tabletop world, shared by scenes, the world and tests.

Frame: the table top lies in the XY plane at ``TABLE_TOP_Z``; X points away
from the robot (thesis Fig. 2.5), the robot base stands at the table's near
edge.
"""

from __future__ import annotations

from dataclasses import dataclass

# Table: centre of its top surface and its half extents (metres).
TABLE_CENTER_XY = (0.55, 0.0)
TABLE_HALF_EXTENTS = (0.30, 0.40)
TABLE_TOP_Z = 0.0

# Area where scenes place bricks: in easy reach of the Panda, in view of the camera.
SCENE_CENTER_XY = (0.50, 0.0)
SCENE_MAX_HALF_EXTENTS = (0.15, 0.20)

# Bricks beyond this box (or below the table top) have escaped: counted as lost.
WORKSPACE_MIN = (-0.2, -0.8, -0.05)
WORKSPACE_MAX = (1.2, 0.8, 1.0)


@dataclass(frozen=True)
class BrickSpec:
    """One brick of a scene: size class, colour name and pose of its centre."""

    size: str  # key of perception.palette.BRICK_SIZES
    color: str  # key of perception.palette.COLORS
    x: float
    y: float
    z: float  # centre height above the table top
    yaw: float = 0.0  # radians about Z
    line: int | None = None  # where it came from in a scene file (for errors)
    col: int | None = None
