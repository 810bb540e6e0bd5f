"""Synthetic shelf beliefs for the planner tests: boxes and free voxels as a test says."""

from __future__ import annotations

import numpy as np

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief, VoxelBelief, VoxelGrid
from bt_clutter.domain.shelf import SHELF

EYE = np.array([0.0, 0.0, SHELF.support_z + 0.19])


def box(i: int, lo, hi) -> ObjectBox:
    """Perceived object ``i``, the box ``lo..hi`` (planning and measured bounds alike)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return ObjectBox(i, lo, hi, lo, hi, np.array([0.2, 0.2, 0.8]), 100)


def synthetic_belief(objects: list[ObjectBox], free_fn) -> ShelfBelief:
    """A belief on the shelf's grid with voxels free where ``free_fn(centres)`` says (the
    objects' own voxels occupied)."""
    lo = np.array([SHELF.front_x, SHELF.center_y - 0.3, SHELF.support_z])
    hi = np.array([SHELF.back_x, SHELF.center_y + 0.3, SHELF.support_z + 0.12])
    grid = VoxelGrid.from_bounds(lo, hi, 0.01)
    occupied = grid.in_boxes(np.array([o.lo for o in objects]), np.array([o.hi for o in objects]))
    free = free_fn(grid.centers()) & ~occupied
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -SHELF.support_z]), SHELF.support_z, lo, hi, EYE,
                       objects, None, VoxelBelief(grid, free, occupied))
