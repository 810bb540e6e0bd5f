"""Target-pose samples (thesis 3.4.1 planning c): where the hidden target could stand."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from bt_clutter.beliefs.shelf import VoxelBelief
from bt_clutter.planners.shelf.settings import (
    SearchParams,
)


def footprint_overlap(lo: np.ndarray, hi: np.ndarray, other_lo: np.ndarray,
                      other_hi: np.ndarray) -> np.ndarray:
    """(n,) area of the intersection of the footprints of the boxes ``lo..hi`` (n, 3) and
    of the box ``other_lo..other_hi``, as a fraction of the smaller of each pair."""
    dx = np.minimum(hi[:, 0], other_hi[0]) - np.maximum(lo[:, 0], other_lo[0])
    dy = np.minimum(hi[:, 1], other_hi[1]) - np.maximum(lo[:, 1], other_lo[1])
    inter = np.clip(dx, 0.0, None) * np.clip(dy, 0.0, None)
    area = (hi[:, 0] - lo[:, 0]) * (hi[:, 1] - lo[:, 1])
    other = float((other_hi[0] - other_lo[0]) * (other_hi[1] - other_lo[1]))
    result: np.ndarray = inter / np.maximum(np.minimum(area, other), 1e-12)
    return result


def target_lattice(size: Sequence[float], counts: Sequence[int], skip_bottom: float) -> np.ndarray:
    """(P, 3) points filling the target's box in its own frame, z from the support up
    (the lowest ``skip_bottom`` left out: that layer is never seen free anyway)."""
    nx, ny, nz = counts
    sx, sy, sz = size
    xs = (np.arange(nx) + 0.5) / nx * sx - sx / 2.0
    ys = (np.arange(ny) + 0.5) / ny * sy - sy / 2.0
    zs = skip_bottom + (np.arange(nz) + 0.5) / nz * (sz - skip_bottom)
    g = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1)
    return g.reshape(-1, 3)


def sample_target_poses(voxels: VoxelBelief, support_z: float, params: SearchParams,
                        rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``k_t`` valid target poses ``(x, y, yaw)`` and their points' voxel indices (k, P).

    Candidate centres are drawn uniformly over the voxel columns that are not free
    up to the target's height (a valid pose's centre must stand in one), yaw
    uniformly; a pose is valid when every point lies in the grid and none in a
    free voxel (thesis 3.4.1 planning c), nor with ``seen_free_stays_free`` in one seen
    free before a box was put there. A pose whose points all stand on such
    columns is valid at once, so only the poses near an edge of the hidden space
    have their points checked one by one.
    """
    grid = voxels.grid
    lattice = target_lattice(params.sampling.target_size, params.sampling.target_points, grid.size)
    lattice[:, 2] += support_z
    # Where the target cannot stand: space seen free, also where a box stands now.
    flat_free: np.ndarray = np.asarray(
        voxels.seen_free if params.sampling.seen_free_stays_free else voxels.free)
    free = flat_free.reshape(grid.shape)
    top = min(grid.shape[2], int(math.ceil(params.sampling.target_size[2] / grid.size)))
    column_ok = np.asarray(~free[:, :, 1:top].any(axis=2))
    cells = np.argwhere(column_ok)
    empty = (np.zeros((0, 3)), np.zeros((0, len(lattice)), dtype=np.int64))
    if len(cells) == 0:
        return empty
    # The lattice's distinct (x, y) positions: a pose whose points all stand on such
    # columns is valid at once; only the others have each point checked.
    columns_xy = np.unique(lattice[:, :2], axis=0)
    poses: list[np.ndarray] = []
    have = 0
    for _ in range(params.sampling.sample_batches):
        n = 2 * params.sampling.k_t
        pick = cells[rng.integers(len(cells), size=n)]
        xy = grid.lo[:2] + (pick + rng.random((n, 2))) * grid.size
        yaw = rng.random(n) * (math.pi / 2.0)  # the target's square section: yaw mod 90 deg
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        px = xy[:, 0:1] + c * columns_xy[None, :, 0] - s * columns_xy[None, :, 1]
        py = xy[:, 1:2] + s * columns_xy[None, :, 0] + c * columns_xy[None, :, 1]
        i = np.floor((px - grid.origin[0]) / grid.size).astype(np.int64)
        j = np.floor((py - grid.origin[1]) / grid.size).astype(np.int64)
        inside = ((i >= 0) & (i < grid.shape[0]) & (j >= 0) & (j < grid.shape[1])).all(axis=1)
        sure = np.zeros(n, dtype=bool)
        sure[inside] = column_ok[i[inside], j[inside]].all(axis=1)
        check = np.flatnonzero(inside & ~sure)
        valid = sure
        if len(check):
            idx = _lattice_voxels(grid, lattice, xy[check], yaw[check])
            ok = np.all(idx >= 0, axis=1)
            ok[ok] = ~flat_free[idx[ok]].any(axis=1)
            valid[check] = ok
        take = np.flatnonzero(valid)[: params.sampling.k_t - have]
        poses.append(np.stack([xy[take, 0], xy[take, 1], yaw[take]], axis=1))
        have += len(take)
        if have >= params.sampling.k_t:
            break
    if have == 0:
        return empty
    out = np.concatenate(poses)
    return out, _lattice_voxels(grid, lattice, out[:, :2], out[:, 2])


def _lattice_voxels(grid: Any, lattice: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(n, P) voxel index of every lattice point of the poses ``xy``, ``yaw`` (-1 outside).

    The lattice is a stack of identical layers: the (x, y) positions are turned once
    per pose and combined with each layer's height."""
    columns_xy, col_of = np.unique(lattice[:, :2], axis=0, return_inverse=True)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px = xy[:, 0:1] + c * columns_xy[None, :, 0] - s * columns_xy[None, :, 1]
    py = xy[:, 1:2] + s * columns_xy[None, :, 0] + c * columns_xy[None, :, 1]
    nx, ny, nz = grid.shape
    i = np.floor((px - grid.origin[0]) / grid.size).astype(np.int32)
    j = np.floor((py - grid.origin[1]) / grid.size).astype(np.int32)
    column = (i * ny + j) * nz
    column[(i < 0) | (i >= nx) | (j < 0) | (j >= ny)] = -(nx * ny * nz + nz)  # stays negative
    k = np.floor((lattice[:, 2] - grid.origin[2]) / grid.size).astype(np.int32)
    if k.min() < 0 or k.max() >= nz:
        raise ValueError("the target lattice does not fit in the voxel grid's height")
    out = column[:, col_of.ravel()] + k[None, :]
    out[out < 0] = -1
    result: np.ndarray = out.astype(np.int64)
    return result


