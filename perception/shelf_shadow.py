"""The target seen in colour where the depth camera measured nothing (its projector shadow).

A structured-light camera's projector sits beside its lens: beside a foreground edge, a
strip of what the lens sees gets no pattern and no depth (:mod:`bt_clutter.sim.depth_noise`,
item 4). The colour image still shows what stands there. On crowded shelves the target is
often uncovered into such a strip: in 5 of 5 stepped searches of ``experiment shelf`` that
ended with the target visible but not found, every target pixel (86-194) was
target-coloured and had no depth. The depth pipeline never sees it; this module does::

    box = target_in_shadow(frame, support_z, params)   # ObjectBox or None

It measures the target's pose from the colour image and the support plane alone, and
only where that measurement is complete, so that a decoy of the target's colour and
another size is still told apart:

* the blob's lowest pixels must show where it stands: the pixels right below them show
  the support (depth at its height) or nothing (shadow, NaN), never a nearer object
  whose top could be hiding the blob's lower part;
* the lowest pixels' rays meet the support plane at the blob's front face (its x);
* its top, where the highest pixels' rays cross that face, must be the target's height,
  and its width there (the blob's columns) no more than the target's widest extent,
  within ``target_size_tolerance`` as for a target seen with depth.

Pure numpy and scipy on the frame: no simulator truth.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy import ndimage

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.beliefs.shelf import TARGET_ID, ObjectBox
from bt_clutter.perception.bricks import chromaticity
from bt_clutter.perception.voxels import camera_eye, linear_depth

# Below the blob's lowest pixel, look this many rows down for what it stands on.
BELOW_ROWS = 3
# A pixel below shows the support when its height is within this of it (m).
SUPPORT_BAND = 0.01
# Share of the columns below the blob that must show the support or shadow.
MIN_BELOW_SHARE = 0.8


def pixel_rays(frame: CameraFrame, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3) world directions of the rays through pixels ``(u, v)``, scaled to unit
    length along the optical axis: ``eye + depth * ray`` is the pixel's point (the
    convention of :func:`bt_clutter.perception.shelf.unproject`)."""
    x = (2.0 * u - frame.width) / frame.width
    y = -(2.0 * (v + 1.0) - frame.height) / frame.height
    ndc = np.stack([x, y, np.zeros(len(u)), np.ones(len(u))])
    world = np.linalg.inv(frame.projection @ frame.view) @ ndc
    direction = (world[:3] / world[3]).T - camera_eye(frame)
    forward = -frame.view[2, :3]
    result: np.ndarray = direction / (direction @ forward)[:, None]
    return result


def _on_plane(eye: np.ndarray, rays: np.ndarray, z: float) -> np.ndarray:
    """Where ``rays`` from ``eye`` meet the horizontal plane at height ``z`` (N, 3)."""
    t = (z - eye[2]) / np.where(np.abs(rays[:, 2]) < 1e-12, -1e-12, rays[:, 2])
    return eye + t[:, None] * rays


def target_in_shadow(frame: CameraFrame, support_z: float,
                     params: Mapping[str, Any]) -> ObjectBox | None:
    """The target, measured from target-coloured pixels without depth (module docstring),
    or None. ``params``: the shelf pipeline's (target colour, size and their tolerances,
    ``min_target_pixels``, ``roi_min``/``roi_max``)."""
    rgb = np.asarray(frame.rgb, dtype=np.float64)[..., :3] / 255.0
    depth = linear_depth(frame)
    chroma = chromaticity(rgb.reshape(-1, 3)).reshape(rgb.shape)
    t_chroma = np.asarray(params["target_chroma"], dtype=float)
    colored = np.linalg.norm(chroma - t_chroma, axis=2) < float(params["target_chroma_tolerance"])
    blobs, n = ndimage.label(colored & np.isnan(depth), structure=np.ones((3, 3)))
    if n == 0:
        return None
    sizes = np.bincount(blobs.ravel(), minlength=n + 1)
    eye = camera_eye(frame)
    t_size = np.asarray(params["target_size"], dtype=float)
    tol = float(params["target_size_tolerance"])
    best: ObjectBox | None = None
    for k in np.flatnonzero(sizes >= int(params["min_target_pixels"])):
        if k == 0:
            continue
        v, u = np.nonzero(blobs == k)
        box = _measure(frame, depth, eye, u, v, support_z, t_size, tol, params)
        if box is not None and (best is None or box.points > best.points):
            best = box
    return best


def _measure(frame: CameraFrame, depth: np.ndarray, eye: np.ndarray, u: np.ndarray,
             v: np.ndarray, support_z: float, t_size: np.ndarray, tol: float,
             params: Mapping[str, Any]) -> ObjectBox | None:
    cols = np.unique(u)
    bottom = np.array([v[u == c].max() for c in cols])
    top = np.array([v[u == c].min() for c in cols])
    # What it stands on: below each column's lowest pixel, the support or shadow.
    below_ok = 0
    for c, b in zip(cols, bottom, strict=True):
        rows = np.arange(b + 1, min(b + 1 + BELOW_ROWS, frame.height))
        d = depth[rows, c]
        seen = np.isfinite(d)
        if len(rows) == 0 or not seen.any():
            below_ok += int(len(rows) > 0)  # shadow below too
            continue
        rays = pixel_rays(frame, np.full(int(seen.sum()), float(c)), rows[seen].astype(float))
        z = eye[2] + d[seen] * rays[:, 2]
        below_ok += int(np.all(np.abs(z - support_z) < SUPPORT_BAND))
    if below_ok < MIN_BELOW_SHARE * len(cols):
        return None  # its lower part may be hidden: its height and place are not measured
    # The front face: where the lowest pixels' rays meet the support.
    low_rays = pixel_rays(frame, cols.astype(float), bottom.astype(float))
    foot = _on_plane(eye, low_rays, support_z)
    front_x = float(np.median(foot[:, 0]))
    # The top: where the highest pixels' rays cross the plane x = front_x.
    rays = pixel_rays(frame, cols.astype(float), top.astype(float))
    t = (front_x - eye[0]) / np.where(np.abs(rays[:, 0]) < 1e-12, 1e-12, rays[:, 0])
    tops = eye + t[:, None] * rays
    height = float(np.median(tops[:, 2])) - support_z
    # Its width: where the lowest pixels' rays cross the front face.
    t = (front_x - eye[0]) / np.where(np.abs(low_rays[:, 0]) < 1e-12, 1e-12, low_rays[:, 0])
    across = eye[1] + t * low_rays[:, 1]
    y_lo, y_hi = float(across.min()), float(across.max())
    if abs(height - t_size[2]) > tol or y_hi - y_lo > float(np.hypot(t_size[0], t_size[1])) + tol:
        return None
    roi_lo, roi_hi = np.asarray(params["roi_min"], float), np.asarray(params["roi_max"], float)
    lo = np.array([front_x, y_lo, support_z])
    if np.any(lo[:2] < roi_lo[:2]) or np.any(np.array([front_x, y_hi]) > roi_hi[:2]):
        return None  # not on the shelf
    # The known size behind the face seen, as for a target seen with depth.
    hi = np.array([min(front_x + min(t_size[0], t_size[1]), roi_hi[0]), y_hi,
                   support_z + height])
    color = np.asarray(frame.rgb, dtype=np.float64)[v, u, :3].mean(axis=0) / 255.0
    return ObjectBox(TARGET_ID, lo.copy(), hi.copy(), lo, hi, color, len(u), False, False,
                     is_target=True)
