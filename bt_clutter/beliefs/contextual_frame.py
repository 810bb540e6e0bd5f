"""One observation of the shelf during a contextual search: the camera frame plus the task.

The shelf world of contextual object search hands perception what the
camera sees (a :class:`~bt_clutter.beliefs.frames.CameraFrame`, as the plain
shelf world does) together with what the robot knows about itself and its
task: the category ``c*`` of the object it looks for, the shape of the cell grid
the search reasons over (:class:`~bt_clutter.domain.front_cells.FrontCells`,
as a grid view carries its rows and columns) and how many of its rows the arm
can put objects into (and how many of them the level hand reaches), and the records of the
objects it has put on its holding tray (each ``{"label", "tray_slot",
"size", ...}``: a robot knows what it put down; the camera does not see the
tray). Shelf perception reads ``.frame`` and ignores the rest.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from bt_clutter.beliefs.frames import CameraFrame


@dataclass(frozen=True)
class ContextualFrame:
    frame: CameraFrame
    target_category: str
    # Given by the world (its scene decides the grid): no second set of defaults here.
    columns: int
    rows: int
    reach_rows: int  # depth rows the arm can put objects into (front first)
    # Depth rows whose objects the level hand grasps (the robot's reach model); deeper rows
    # are the pitched hand's.
    level_rows: int
    held: tuple[Mapping[str, Any], ...]  # tray records with a "label"
    target_label: str = "target"
