"""Geometry of the simulated tabletop world beyond what the robot knows a priori.

The table, scene area, work area and reach that perception and primitives
rely on are in :mod:`bt_clutter.domain.tabletop`; this module adds what only
the simulator builds: the floor, the bins' construction and the box beyond
which a brick has escaped. Lengths in metres, same frame.
"""

from __future__ import annotations

from bt_clutter.domain.tabletop import TABLE_TOP_Z

# Bricks beyond this box (or below the table top) have escaped: counted as lost.
WORKSPACE_MIN = (-0.2, -0.8, -0.05)
WORKSPACE_MAX = (1.2, 0.8, 1.0)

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


def bin_centers(labels: list[str] | tuple[str, ...]) -> dict[str, tuple[float, float]]:
    """Centres (x, y) of one bin per label, in the row beside the table, in label order."""
    n = len(labels)
    x0 = BIN_ROW_CENTER_X - BIN_PITCH * (n - 1) / 2.0
    return {label: (x0 + i * BIN_PITCH, BIN_ROW_Y) for i, label in enumerate(labels)}

