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

# Where pushes may move bricks: the scene area plus a margin, still in top-down
# reach (spread and tumble turn a push around rather than leave it).
WORK_AREA_MIN = (SCENE_CENTER_XY[0] - SCENE_MAX_HALF_EXTENTS[0] - 0.03,
                 SCENE_CENTER_XY[1] - SCENE_MAX_HALF_EXTENTS[1] - 0.03)
WORK_AREA_MAX = (SCENE_CENTER_XY[0] + SCENE_MAX_HALF_EXTENTS[0] + 0.03,
                 SCENE_CENTER_XY[1] + SCENE_MAX_HALF_EXTENTS[1] + 0.03)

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


# --------------------------------------------------------------------------- the rest of the world
# (used by sim/tabletop.py and sim/panda.py; see their docstrings)

# The Panda stands on a pedestal before the table's near edge, facing +X, its
# base level with the table top, right below and behind the head camera
# (sim/camera.py) so that, folded at home, it stays out of the camera's view.
ROBOT_BASE_XYZ = (0.0, 0.0, 0.0)
# The table top is this high above the floor (the floor plane lies at -TABLE_HEIGHT).
TABLE_HEIGHT = 0.70
FLOOR_Z = TABLE_TOP_Z - TABLE_HEIGHT

# Bins: open boxes standing on a side stand level with the table top, in a row
# beside the table's -Y edge (thesis: "bins placed on one side of the table at
# known locations"). Inner size, wall thickness and height (metres).
BIN_INNER_HALF = (0.055, 0.055)
BIN_WALL = 0.005
BIN_WALL_HEIGHT = 0.07
BIN_ROW_Y = -0.47
BIN_ROW_CENTER_X = 0.32
BIN_PITCH = 0.13
# Height of the grasp target above the bin floor where a brick is released.
BIN_DROP_HEIGHT = 0.16

# Horizontal distance from the robot base beyond which a brick on the table
# cannot be picked top-down: such a brick counts as lost (thesis 2.6).
REACH_RADIUS = 0.72


def bin_centers(labels: list[str] | tuple[str, ...]) -> dict[str, tuple[float, float]]:
    """Centres (x, y) of one bin per label, in the row beside the table, in label order."""
    n = len(labels)
    x0 = BIN_ROW_CENTER_X - BIN_PITCH * (n - 1) / 2.0
    return {label: (x0 + i * BIN_PITCH, BIN_ROW_Y) for i, label in enumerate(labels)}

# Pushes (spread, tumble) keep the bricks they drive within this distance of the
# robot base: inside REACH_RADIUS with room for a brick's length, so a brick
# pushed along with the target does not end beyond reach either.
PUSH_RADIUS = REACH_RADIUS - 0.05
# How far ahead of the fingers' end point a push may drive bricks: the pushed
# brick's own half length plus one more brick shoved ahead of it.
PUSH_FRONT_MARGIN = 0.05
