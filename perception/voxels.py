"""The voxel belief of the shelf, updated from depth images (thesis 3.4.1, planning a).

Each update projects every voxel (its centre and corners) into the camera
and compares its depth with the depth the camera measured there: a voxel
lying entirely in front of the measured surface is seen *free*
(:func:`carve_free`, conservative: a free voxel is truly empty). Pixels where
nothing was hit (the far plane) count as far away; a pixel without a measurement (NaN,
a noisy camera's projector shadows and edge dropouts: :mod:`bt_clutter.sim.depth_noise`)
counts as far as a lower bound of its depth (:func:`missing_lower_bound`).

Knowledge is kept across moves: ``seen_free`` only grows, and a voxel is
occupied when it lies inside one of the *current* object boxes, so space seen
free behind an object stays free after the object is moved (Fig. 3.10l) and
space an object was moved into is occupied, not free::

    belief = update_voxels(None, grid, frame, boxes_lo, boxes_hi)
    belief = update_voxels(belief, grid, next_frame, new_lo, new_hi)   # same grid

Why a numpy grid and not OctoMap (``pyoctomap``): the shelf's planning box at
1 cm is about 20,000 voxels, which numpy projects and classifies in a few
milliseconds, and the planner needs the states as flat arrays anyway.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import minimum_filter

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.beliefs.shelf import VoxelBelief, VoxelGrid

# Depth-buffer values at or beyond this are background (nothing hit).
FAR_EPS = 1e-6
# Extra margin (m) a voxel must stay in front of the measured surface to be free.
DEPTH_MARGIN = 0.002


def linear_depth(frame: CameraFrame) -> np.ndarray:
    """(H, W) distance along the optical axis, metres; ``inf`` where nothing was hit, NaN
    where the sensor gave no measurement."""
    d = np.asarray(frame.depth_buffer, dtype=np.float64)
    z = frame.far * frame.near / (frame.far - (frame.far - frame.near) * d)
    return np.where(d >= 1.0 - FAR_EPS, np.inf, z)


def missing_lower_bound(z: np.ndarray) -> np.ndarray:
    """(H, W) depth with each missing pixel (NaN) replaced by a lower bound of what it saw.

    A structured-light camera loses a pixel when its projector does not light it (the
    surface lies behind an occluder on the projector's side, along the image row: the
    occluder's pixels end the missing run in that row) or when the pixel straddles a depth
    edge (its surface is one of those around it). Either way the surface lies at least as
    far as the nearest of: the valid pixels ending its run in the row, on both sides, and
    its valid 3 x 3 neighbours. Space in front of that is free along its ray, as it is
    for a measured pixel. Valid pixels (and inf, nothing hit) are returned as they are."""
    missing = np.isnan(z)
    if not missing.any():
        return z
    h, w = z.shape
    cols = np.broadcast_to(np.arange(w), (h, w))
    left = np.maximum.accumulate(np.where(missing, -1, cols), axis=1)
    right = np.minimum.accumulate(np.where(missing, w, cols)[:, ::-1], axis=1)[:, ::-1]
    padded = np.concatenate([np.full((h, 1), np.inf), np.where(missing, np.inf, z),
                             np.full((h, 1), np.inf)], axis=1)
    rows = np.arange(h)[:, None]
    run_ends = np.minimum(padded[rows, left + 1], padded[rows, right + 1])
    around = minimum_filter(np.where(missing, np.inf, z), size=3, mode="nearest")
    return np.where(missing, np.minimum(run_ends, around), z)


def camera_eye(frame: CameraFrame) -> np.ndarray:
    """The camera's position in the world (from the view matrix)."""
    return np.linalg.inv(frame.view)[:3, 3].copy()


def project(frame: CameraFrame, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel ``u``, ``v`` (floats, the renderer's convention, see perception.cloud) and the
    depth along the optical axis of world points (N, 3)."""
    h = np.hstack([points, np.ones((len(points), 1))])
    cam = h @ frame.view.T
    depth = -cam[:, 2]
    clip = cam @ frame.projection.T
    w = np.where(np.abs(clip[:, 3]) < 1e-12, 1e-12, clip[:, 3])
    u = (clip[:, 0] / w + 1.0) * frame.width / 2.0
    v = (1.0 - clip[:, 1] / w) * frame.height / 2.0 - 1.0
    return u, v, depth


def carve_free(grid: VoxelGrid, frame: CameraFrame, margin: float = DEPTH_MARGIN) -> np.ndarray:
    """(count,) bool: voxels this frame sees entirely in front of the measured surface.

    A voxel is free when its centre and all 8 corners project into the image
    in front of the nearest depth measured within one pixel of their pixel
    (a 3x3 minimum filter absorbs the rounding to pixels). Anything standing
    between the camera and the voxel covers a contiguous patch of pixels at
    least two wide (objects are centimetres across, a voxel spans a few
    pixels), so it covers one of those nine windows: the test never carves a
    voxel behind a surface. Measured against pybullet ray casts on rendered
    shelves: no false free voxel, about 80% of the truly visible ones carved
    (the layer touching the support never is: its bottom lies on it). A pixel without a
    measurement counts at a lower bound of its depth (:func:`missing_lower_bound`).
    """
    # A pixel without a measurement (NaN) vouches for the space in front of a lower bound
    # of its depth only.
    nearest = minimum_filter(missing_lower_bound(linear_depth(frame)), size=3, mode="nearest")

    def in_front(points: np.ndarray) -> np.ndarray:
        u, v, depth = project(frame, points)
        ui, vi = np.rint(u).astype(np.int64), np.rint(v).astype(np.int64)
        inside = ((ui >= 0) & (ui < frame.width) & (vi >= 0) & (vi < frame.height)
                  & (depth > frame.near))
        ok = np.zeros(len(points), dtype=bool)
        ok[inside] = depth[inside] + margin < nearest[vi[inside], ui[inside]]
        return ok

    # Neighbouring voxels share corners: test the lattice of corners once.
    nx, ny, nz = grid.shape
    axes = [grid.origin[a] + np.arange(grid.shape[a] + 1) * grid.size for a in range(3)]
    lattice = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    ok = in_front(lattice).reshape(nx + 1, ny + 1, nz + 1)
    free = in_front(grid.centers()).reshape(grid.shape)
    for di in (0, 1):
        for dj in (0, 1):
            for dk in (0, 1):
                free &= ok[di:di + nx, dj:dj + ny, dk:dk + nz]
    return free.ravel()


def update_voxels(previous: VoxelBelief | None, grid: VoxelGrid, frame: CameraFrame,
                  boxes_lo: np.ndarray, boxes_hi: np.ndarray,
                  margin: float = DEPTH_MARGIN) -> VoxelBelief:
    """The belief after one more frame: ``seen_free`` grows by what this frame sees free,
    ``occupied`` is the voxels inside the current object boxes ``boxes_lo[i]..boxes_hi[i]``.

    ``previous`` must be on the same grid (the planning box is fixed by the first
    observation), or None to start.
    """
    if previous is not None and previous.grid != grid:
        raise ValueError("the voxel belief's grid changed between observations")
    seen = carve_free(grid, frame, margin)
    if previous is not None:
        seen |= previous.seen_free
    occupied = grid.in_boxes(np.asarray(boxes_lo, dtype=float).reshape(-1, 3),
                             np.asarray(boxes_hi, dtype=float).reshape(-1, 3))
    return VoxelBelief(grid, seen, occupied)
