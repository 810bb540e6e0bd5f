"""The sorting bins beside the table: open boxes on a stand level with the table top.

One bin per label (colour names when sorting by colour, size classes when
sorting by size), in a row along the table's -Y edge (:func:`sim.layout.bin_centers`).
Where the bins are is a priori knowledge: primitives get each bin's drop
position; whether a brick lies *in* a bin is ground truth, for metrics only::

    bins = create_bins(client, ["red", "green"])
    bins["red"].drop_position     # where to open the gripper above it
    bins["red"].contains(pos)     # ground truth test of a brick position
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from bt_clutter.domain.duplo import COLORS
from bt_clutter.domain.tabletop import TABLE_TOP_Z
from bt_clutter.domain.vectors import Point
from bt_clutter.sim.layout import (
    BIN_DROP_HEIGHT,
    BIN_INNER_HALF,
    BIN_WALL,
    BIN_WALL_HEIGHT,
    FLOOR_Z,
    bin_centers,
)

BIN_FLOOR_THICKNESS = 0.004
STAND_COLOR = (0.45, 0.45, 0.48, 1.0)
WALL_COLOR = (0.85, 0.85, 0.85, 1.0)


@dataclass
class Bin:
    label: str
    center: tuple[float, float]  # (x, y) of the inner box
    body: int

    @property
    def floor_z(self) -> float:
        return TABLE_TOP_Z + BIN_FLOOR_THICKNESS

    @property
    def drop_position(self) -> np.ndarray:
        """Grasp-target position above the bin's centre where a brick is released."""
        return np.array([self.center[0], self.center[1], TABLE_TOP_Z + BIN_DROP_HEIGHT])

    def contains(self, pos: Point, margin: float = 0.002) -> bool:
        """Whether a point (a brick centre) lies inside the bin's inner volume."""
        x, y, z = (float(v) for v in pos)
        hx, hy = BIN_INNER_HALF
        # Any height over the floor counts: bricks heaped above the walls are still in the bin.
        return (abs(x - self.center[0]) <= hx + margin and abs(y - self.center[1]) <= hy + margin
                and TABLE_TOP_Z - margin <= z <= TABLE_TOP_Z + 0.5)


def _bin_body(client: int, center: tuple[float, float], floor_rgba: Point) -> int:
    hx, hy = BIN_INNER_HALF
    w, h, t = BIN_WALL, BIN_WALL_HEIGHT, BIN_FLOOR_THICKNESS
    # (half extents, centre relative to the bin origin at table height)
    parts = [
        ((hx + w, hy + w, t / 2), (0.0, 0.0, t / 2)),  # floor
        ((w / 2, hy + w, h / 2), (hx + w / 2, 0.0, h / 2)),  # +x wall
        ((w / 2, hy + w, h / 2), (-hx - w / 2, 0.0, h / 2)),  # -x wall
        ((hx, w / 2, h / 2), (0.0, hy + w / 2, h / 2)),  # +y wall
        ((hx, w / 2, h / 2), (0.0, -hy - w / 2, h / 2)),  # -y wall
    ]
    col = p.createCollisionShapeArray(
        shapeTypes=[p.GEOM_BOX] * len(parts), halfExtents=[list(a) for a, _ in parts],
        collisionFramePositions=[list(b) for _, b in parts], physicsClientId=client)
    vis = p.createVisualShapeArray(
        shapeTypes=[p.GEOM_BOX] * len(parts), halfExtents=[list(a) for a, _ in parts],
        visualFramePositions=[list(b) for _, b in parts],
        rgbaColors=[list(floor_rgba)] + [list(WALL_COLOR)] * 4, physicsClientId=client)
    return p.createMultiBody(0.0, col, vis, basePosition=[center[0], center[1], TABLE_TOP_Z],
                             physicsClientId=client)


def create_bins(client: int, labels: Sequence[str]) -> dict[str, Bin]:
    """A stand and one bin per label (in order) beside the table."""
    centers = bin_centers(list(labels))
    hx, hy = BIN_INNER_HALF
    xs = [c[0] for c in centers.values()]
    y = next(iter(centers.values()))[1]
    sx = (max(xs) - min(xs)) / 2 + hx + BIN_WALL + 0.01
    sy = hy + BIN_WALL + 0.01
    height = TABLE_TOP_Z - FLOOR_Z
    stand_half = [sx, sy, height / 2]
    stand_col = p.createCollisionShape(p.GEOM_BOX, halfExtents=stand_half, physicsClientId=client)
    stand_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=stand_half, rgbaColor=STAND_COLOR,
                                    physicsClientId=client)
    p.createMultiBody(0.0, stand_col, stand_vis,
                      basePosition=[(max(xs) + min(xs)) / 2, y, TABLE_TOP_Z - height / 2],
                      physicsClientId=client)
    bins: dict[str, Bin] = {}
    for label, center in centers.items():
        rgba = [*COLORS[label], 1.0] if label in COLORS else [0.3, 0.3, 0.3, 1.0]
        bins[label] = Bin(label, center, _bin_body(client, center, rgba))
    return bins
