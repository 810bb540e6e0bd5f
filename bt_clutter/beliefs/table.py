"""The tabletop belief: what perception tells the sorting tree about the table.

Everything here is computed from a :class:`~perception.frame.CameraFrame`
only; the simulator's ground truth never enters a belief.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np


class RegionState(StrEnum):
    """Thesis section 2.3 (Fig. 2.3)."""

    UNCLUTTERED = "uncluttered"  # no two objects touching or too close to segment/grasp
    CLUTTERED = "cluttered"  # every object close to another, all lie on the table
    PILED = "piled"  # some objects lie on top of others


@dataclass
class Brick:
    """One segmented object (spatial + colour clustering)."""

    id: int
    region: int
    points: np.ndarray  # (N, 3) world frame, metres
    colors: np.ndarray  # (N, 3) float in [0, 1]
    centroid: np.ndarray  # (3,)
    yaw: float  # principal axis in the table plane, radians, in (-pi/2, pi/2]
    extent: np.ndarray  # (3,) length along principal axis, width across, height above table
    top_z: float  # highest point, metres (world)
    color: str  # nearest named colour ("red", "blue", ...)
    size: str  # "2x2" or "2x4", from the extent
    neighbours: int = 0  # number of bricks it is close to or touches
    # Axis-aligned bounds of its points (world frame), for display and planners.
    bbox_min: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bbox_max: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # Whether the camera saw enough of its top face to tell its size (``size`` is then a
    # claim; else the footprint model's best guess, see perception.bricks.size_known).
    size_known: bool = True

    def label(self, sort_by: str) -> str:
        """The bin label this brick belongs to when sorting by ``sort_by``."""
        return self.color if sort_by == "color" else self.size


@dataclass
class Region:
    """A spatial cluster of object points, separated from others by a minimum gap."""

    id: int
    state: RegionState
    brick_ids: list[int]
    bbox_min: np.ndarray  # (3,)
    bbox_max: np.ndarray  # (3,)
    points: np.ndarray  # (N, 3)

    @property
    def center(self) -> np.ndarray:
        result: np.ndarray = (self.bbox_min + self.bbox_max) / 2.0
        return result


@dataclass
class TableBelief:
    """The whole table as perceived at ``stamp``."""

    stamp: float
    table_z: float  # height of the fitted table plane at the scene centre (NaN: none in view)
    bricks: list[Brick] = field(default_factory=list)
    regions: list[Region] = field(default_factory=list)
    cloud: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # object points
    # Tracking: the next brick id never used in this run (ids follow bricks across beliefs).
    next_id: int = 0
    # Footprint splits of colour point sets seen before (perception.split), for reuse.
    split_cache: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)

    def brick(self, brick_id: int) -> Brick:
        return next(b for b in self.bricks if b.id == brick_id)

    def region(self, region_id: int) -> Region:
        return next(r for r in self.regions if r.id == region_id)

    def bricks_in(self, region: Region) -> list[Brick]:
        return [b for b in self.bricks if b.region == region.id]

    def isolated_bricks(self) -> list[Brick]:
        """Bricks of uncluttered regions: safe to pick directly."""
        free = {r.id for r in self.regions if r.state == RegionState.UNCLUTTERED}
        return [b for b in self.bricks if b.region in free]

    @property
    def empty(self) -> bool:
        return not self.bricks

    def summary(self) -> str:
        """One line for logs and the recording's blackboard view."""
        states = ", ".join(f"{r.id}:{r.state.value}({len(r.brick_ids)})" for r in self.regions)
        return f"TableBelief t={self.stamp:.2f}s: {len(self.bricks)} bricks; regions {states or 'none'}"

    def log_to(self, recorder: Any) -> None:
        """Object cloud, region boxes (coloured by state) and brick boxes under ``world/``."""
        recorder.points("world/cloud", self.cloud, radii=0.0015)
        if self.regions:
            recorder.boxes(
                "world/regions",
                centers=[r.center for r in self.regions],
                half_sizes=[(r.bbox_max - r.bbox_min) / 2.0 for r in self.regions],
                labels=[f"region {r.id}: {r.state.value}" for r in self.regions],
                colors=[STATE_COLORS[r.state] for r in self.regions],
            )
        else:
            recorder.clear("world/regions")
        if self.bricks:
            recorder.boxes(
                "world/bricks",
                centers=[b.centroid for b in self.bricks],
                half_sizes=[b.extent / 2.0 for b in self.bricks],
                # "2x4?": a guessed size (size_known false).
                labels=[f"#{b.id} {b.color} {b.size}{'' if b.size_known else '?'} "
                        f"(n={b.neighbours})" for b in self.bricks],
                quaternions=[(0.0, 0.0, float(np.sin(b.yaw / 2)), float(np.cos(b.yaw / 2)))
                             for b in self.bricks],
            )
        else:
            recorder.clear("world/bricks")


STATE_COLORS = {
    RegionState.UNCLUTTERED: (40, 200, 40),
    RegionState.CLUTTERED: (240, 180, 20),
    RegionState.PILED: (230, 40, 40),
}
