"""Depth image -> metric point cloud in the world frame.

The inverse of the camera projection: each pixel's OpenGL depth-buffer value
and its pixel coordinates give normalised device coordinates, which
``inv(projection @ view)`` maps back to homogeneous world points. Pure numpy,
vectorised over the image, so a 320x240 frame unprojects in about a
millisecond::

    points, colors = frame_to_points(frame)   # (N, 3) metres, (N, 3) in [0, 1]

Pixel convention of pybullet's TINY renderer (measured against rendered boxes): NDC x is
taken at pixel ``u`` and NDC y at ``v + 1`` (pixel corners, not centres).
Far-plane pixels (nothing hit) and pixels without a measurement (NaN: a noisy
camera's shadows and dropouts, :mod:`bt_clutter.sim.depth_noise`) are dropped.
"""

from __future__ import annotations

import numpy as np

from bt_clutter.beliefs.frames import CameraFrame

# Depth-buffer values at or beyond this are background (the far plane).
FAR_EPS = 1e-6


def _pixel_grid(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    u = np.arange(width, dtype=np.float64)
    v = np.arange(height, dtype=np.float64)
    x_ndc = (2.0 * u - width) / width
    y_ndc = -(2.0 * (v + 1.0) - height) / height
    return np.broadcast_to(x_ndc[None, :], (height, width)), np.broadcast_to(
        y_ndc[:, None], (height, width)
    )


def frame_to_points(
    frame: CameraFrame, mask: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) and their colours (N, 3) in [0, 1] of all valid pixels.

    ``mask`` (H, W) bool optionally restricts the pixels; points are returned
    in row-major pixel order, so the result is deterministic.
    """
    depth = np.asarray(frame.depth_buffer, dtype=np.float64)
    valid = depth < 1.0 - FAR_EPS  # False for NaN: no measurement
    if mask is not None:
        valid &= mask
    x_ndc, y_ndc = _pixel_grid(frame.width, frame.height)
    ndc = np.stack(
        [x_ndc[valid], y_ndc[valid], 2.0 * depth[valid] - 1.0, np.ones(int(valid.sum()))],
        axis=0,
    )
    inv = np.linalg.inv(frame.projection @ frame.view)
    world = inv @ ndc
    points = (world[:3] / world[3]).T
    colors = frame.rgb[valid].astype(np.float64) / 255.0
    return np.ascontiguousarray(points), colors


def pixel_indices(frame: CameraFrame) -> np.ndarray:
    """(N,) flat pixel index of each point :func:`frame_to_points` returns (no mask)."""
    valid = np.asarray(frame.depth_buffer) < 1.0 - FAR_EPS
    return np.flatnonzero(valid.ravel())


def points_to_pixels(frame: CameraFrame, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel ``(u, v)`` of world points: the exact inverse of :func:`frame_to_points`' convention."""
    h = np.hstack([points, np.ones((len(points), 1))]) @ (frame.projection @ frame.view).T
    ndc = h[:, :3] / h[:, 3:4]
    u = np.rint((ndc[:, 0] + 1.0) * frame.width / 2.0).astype(np.int64)
    v = np.rint((1.0 - ndc[:, 1]) * frame.height / 2.0).astype(np.int64) - 1
    return np.clip(u, 0, frame.width - 1), np.clip(v, 0, frame.height - 1)
