"""The shelf seen as a grid of cells: front-view columns by depth rows (thesis 4.3 on a shelf).

Contextual object search reasons over cells (the co-occurrence MRF's sites,
eq. 4.1). On the shelf a cell is a band of depth (a *row*, row 0 at the front)
within a sector of the camera's view (a *column*): the cells of one column
line up along the camera's rays, so an object in a cell hides the cells behind
it, as in the grid world of 3.2. The geometry is the one the shelf scene
generator stands objects on (:func:`bt_clutter.sim.shelf_scenes.cell_centers`,
a test holds the two equal), so that the generator, perception and the
primitives agree on which cell is which without sharing simulator code.

    >>> cells = FrontCells(columns=4, rows=2)
    >>> cells.cell_of(*cells.center(1, 2))
    (1, 2)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bt_clutter.domain.shelf import CAMERA_EYE, SHELF, ShelfLayout

# The generator's grid (bt_clutter.sim.shelf_scenes imports these): the front row stands
# behind a free strip of FRONT_GAP, rows are ROW_DEPTH deep, columns keep COLUMN_INSET from
# the side walls (m, at the middle row: room for the hand's housing, 10.6 cm either side of
# a grasp, in front of an object in an outer column, in the second row too).
FRONT_GAP = 0.09
ROW_DEPTH = 0.09
COLUMN_INSET = 0.04


@dataclass(frozen=True)
class FrontCells:
    """``columns`` x ``rows`` cells of a shelf, seen from the camera at ``eye``."""

    columns: int = 4
    rows: int = 2
    layout: ShelfLayout = SHELF
    eye: Sequence[float] = CAMERA_EYE

    @property
    def _x_mid(self) -> float:
        """The depth at which columns have equal widths (the middle row of the generator)."""
        xs = self.row_centers_x()
        return float(xs[len(xs) // 2])

    def row_centers_x(self) -> np.ndarray:
        return self.layout.front_x + FRONT_GAP + ROW_DEPTH / 2.0 + np.arange(self.rows) * ROW_DEPTH

    def row_band(self, row: int) -> tuple[float, float]:
        """The x range of a row (m)."""
        x0 = self.layout.front_x + FRONT_GAP + row * ROW_DEPTH
        return x0, x0 + ROW_DEPTH

    def centers(self) -> np.ndarray:
        """``(rows, columns, 2)`` cell centres (x, y)."""
        xs = self.row_centers_x()
        span = self.layout.half_width - COLUMN_INSET
        y_mid = self.layout.center_y - span + (np.arange(self.columns) + 0.5) * (
            2.0 * span / self.columns)
        scale = (xs - self.eye[0]) / (self._x_mid - self.eye[0])
        ys = self.eye[1] + (y_mid[None, :] - self.eye[1]) * scale[:, None]
        return np.stack([np.broadcast_to(xs[:, None], ys.shape), ys], axis=-1)

    def center(self, row: int, column: int) -> tuple[float, float]:
        x, y = self.centers()[row, column]
        return float(x), float(y)

    def column_span(self, column: int, x: float) -> tuple[float, float]:
        """The y range of a column's sector at depth ``x`` (m)."""
        span = self.layout.half_width - COLUMN_INSET
        width = 2.0 * span / self.columns
        scale = (x - self.eye[0]) / (self._x_mid - self.eye[0])
        lo = self.layout.center_y - span + column * width
        return (self.eye[1] + (lo - self.eye[1]) * scale,
                self.eye[1] + (lo + width - self.eye[1]) * scale)

    def column_of(self, x: float, y: float) -> float:
        """The (fractional) column of a point: its ray's sector, counted from -Y."""
        y_mid = self.eye[1] + (y - self.eye[1]) * (self._x_mid - self.eye[0]) / max(
            x - self.eye[0], 1e-6)
        span = self.layout.half_width - COLUMN_INSET
        return (y_mid - self.layout.center_y + span) / (2.0 * span / self.columns)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """``(row, column)`` of the cell holding the point (clipped to the grid)."""
        r = int(np.clip(np.floor((x - self.layout.front_x - FRONT_GAP) / ROW_DEPTH), 0,
                        self.rows - 1))
        c = int(np.clip(np.floor(self.column_of(x, y)), 0, self.columns - 1))
        return r, c

    def masks(self, points: np.ndarray) -> np.ndarray:
        """``(rows * columns, n)`` bool: which cell's volume each point (n, 3) lies in
        (points in front of, behind or beside the grid lie in none)."""
        x, y = points[:, 0], points[:, 1]
        r = np.floor((x - self.layout.front_x - FRONT_GAP) / ROW_DEPTH)
        y_mid = self.eye[1] + (y - self.eye[1]) * (self._x_mid - self.eye[0]) / np.maximum(
            x - self.eye[0], 1e-6)
        span = self.layout.half_width - COLUMN_INSET
        c = np.floor((y_mid - self.layout.center_y + span) / (2.0 * span / self.columns))
        ok = (r >= 0) & (r < self.rows) & (c >= 0) & (c < self.columns)
        index = np.where(ok, r * self.columns + c, -1).astype(np.int64)
        return index[None, :] == np.arange(self.rows * self.columns)[:, None]
