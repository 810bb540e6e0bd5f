"""Rasters of point counts in one orientation, with window sums by summed-area tables.

The cover (:mod:`perception.split.cover`) scores every placement of a footprint
at once: counts per cell, integral images, and window sums by slicing::

    ras = Raster(yaw, origin, (n_u, n_v), cell=0.0015)
    table = Raster.integral(ras.counts(xy), pad=PAD)
    sums = Raster.windows(table, PAD, (n_u - di, n_v - dj), 0, di, dj)
"""

from __future__ import annotations

import math

import numpy as np


def disk(radius: int) -> np.ndarray:
    """Cell offsets (di, dj) of a disk of ``radius`` cells."""
    yy, xx = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    return np.argwhere((xx**2 + yy**2) <= radius**2) - radius


def dilate(grid: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Binary dilation of ``grid`` by a symmetric structure given as cell offsets, zero
    beyond the border: what ``scipy.ndimage.binary_dilation`` computes, by OR-ing a dozen
    shifted slices (ten times faster on these small rasters)."""
    out = np.zeros_like(grid)
    n, m = grid.shape
    for di, dj in offsets.tolist():
        out[max(0, di):n + min(0, di), max(0, dj):m + min(0, dj)] |= \
            grid[max(0, -di):n + min(0, -di), max(0, -dj):m + min(0, -dj)]
    return out


class Raster:
    """Counts of point sets on a grid in one orientation, with window sums."""

    def __init__(self, yaw: float, origin: np.ndarray, shape: tuple[int, int], cell: float) -> None:
        self.yaw, self.origin, self.shape, self.cell = yaw, origin, shape, cell

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # rotate's arithmetic, one coordinate at a time (no (n, 2) temporaries).
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y = xy[:, 0], xy[:, 1]
        i = np.floor((x * c + y * s - self.origin[0]) / self.cell).astype(np.int64)
        j = np.floor((-x * s + y * c - self.origin[1]) / self.cell).astype(np.int64)
        ok = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        return i, j, ok

    def counts(self, xy: np.ndarray,
               cells: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Points per cell; ``cells``: ``self.cells(xy)`` when the caller has it already."""
        if not len(xy):
            return np.zeros(self.shape, dtype=np.int64)
        i, j, ok = self.cells(xy) if cells is None else cells
        flat = np.bincount(i[ok] * self.shape[1] + j[ok], minlength=self.shape[0] * self.shape[1])
        return flat.reshape(self.shape)

    @staticmethod
    def integral(grid: np.ndarray, pad: int = 0) -> np.ndarray:
        """Summed-area table with a zero first row/column, padded by ``pad`` cells of
        edge values on every side (window sums may then reach outside the grid).
        Integer counts: exact sums, and cheaper than floats on the large search rasters."""
        n, m = grid.shape
        out = np.zeros((n + 1 + 2 * pad, m + 1 + 2 * pad), dtype=np.int32)
        inner = out[pad + 1:pad + 1 + n, pad + 1:pad + 1 + m]
        np.cumsum(grid, axis=0, out=inner)
        np.cumsum(inner, axis=1, out=inner)
        if pad:  # edge values: sums stop growing beyond the grid
            out[pad + 1 + n:, :] = out[pad + n, :]
            out[:, pad + 1 + m:] = out[:, pad + m:pad + m + 1]
        return out

    @staticmethod
    def windows(integral: np.ndarray, pad: int, n: tuple[int, int], off: int,
                di: int, dj: int, start: tuple[int, int] = (0, 0)) -> np.ndarray:
        """Sums over [i + off, i + off + di) x [j + off, j + off + dj) for every window
        origin (i, j) in [start, start + n), by slicing a padded summed-area table."""
        a0, b0 = pad + off + start[0], pad + off + start[1]
        a1, b1 = a0 + di, b0 + dj
        return (integral[a1:a1 + n[0], b1:b1 + n[1]] - integral[a0:a0 + n[0], b1:b1 + n[1]]
                - integral[a1:a1 + n[0], b0:b0 + n[1]] + integral[a0:a0 + n[0], b0:b0 + n[1]])


# Cells of padding around a raster's summed-area tables (window offsets reach this far).
PAD = 4
