"""Whether a brick's footprint shows one top face in the colour image: the seam test.

Two same-coloured 2x2s side by side fill a 2x4's footprint: their points are one
colour cluster of a 2x4's shape and size (the gap between them is 1-4 mm, below
the depth camera's 3 mm pixel spacing and its noise). The colour image still sees
the gap: a pixel whose ray passes between the bricks shows a side face, which the
light shades differently from a top face. Depth noise does not move the colour
image, so the test reads it through the footprint's top plane rather than the
noisy points::

    breaks = top_face_breaks(frame, center, yaw, length, width, top_z, rgb, noise)
    has_seam(breaks, width)   # a line of breaks across the middle: two 2x2s

A *break* is a pixel inside the footprint that does not show the top face's shade
of its colour -- a side face, or another object seen through where the footprint
says the top is -- and that nothing higher hides (its depth is not above the top).
A top face seen whole has no breaks in its interior (:func:`interior_breaks`).
"""

from __future__ import annotations

import math

import numpy as np

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.perception.cloud import FAR_EPS, points_to_pixels

# Samples lie this far inside the footprint (m) and this far apart; the test of a top
# face seen whole counts only breaks INTERIOR in from every edge (a footprint off its
# brick by a few millimetres, as a piled one's may be, sees the side face along an edge).
MARGIN = 0.003
STEP = 0.001
INTERIOR = 0.006
# A pixel shows the top face when its brightness is within this share of the top's and
# its chromaticity within this distance of the top's (shades of one palette colour
# differ in brightness only).
SHADE = 0.06
CHROMA = 0.05
# A pixel is hidden by something higher when its depth lies this far above the top (m),
# or 3 standard deviations of the depth noise.
HIDDEN = 0.004
# The seam of two 2x2s lies within this of the 2x4 footprint's middle (m) and shows at
# least SEAM_PIXELS breaks spread over SEAM_SPAN across it, at least twice as many as
# a band of the same width about either 2x2's centre.
SEAM_BAND = 0.003
SEAM_PIXELS = 3
SEAM_SPAN = 0.005
# The control bands' offset from the middle, m.
CONTROL = 0.010


def _pixel_heights(frame: CameraFrame, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """World height of pixels ``(u, v)`` from their (noisy) depth; NaN without one."""
    depth = np.asarray(frame.depth_buffer, dtype=np.float64)[v, u]
    x = (2.0 * u - frame.width) / frame.width
    y = -(2.0 * (v + 1.0) - frame.height) / frame.height
    ndc = np.stack([x, y, 2.0 * depth - 1.0, np.ones(len(u))])
    world = np.linalg.inv(frame.projection @ frame.view) @ ndc
    z = world[2] / world[3]
    return np.where(np.isfinite(depth) & (depth < 1.0 - FAR_EPS), z, np.nan)


def top_face_breaks(frame: CameraFrame, center: np.ndarray, yaw: float, length: float,
                    width: float, top_z: float, top_rgb: np.ndarray, noise: float = 0.0,
                    margin: float = MARGIN) -> np.ndarray:
    """(K, 2) footprint coordinates (along, across ``yaw``, m) of the distinct pixels
    inside the ``length`` x ``width`` footprint at ``center`` that do not show its top
    face (colour ``top_rgb`` in [0, 1]) and are not hidden by something higher."""
    us = np.arange(-length / 2 + margin, length / 2 - margin + 1e-9, STEP)
    vs = np.arange(-width / 2 + margin, width / 2 - margin + 1e-9, STEP)
    if len(us) == 0 or len(vs) == 0:
        return np.zeros((0, 2))
    gu, gv = (a.ravel() for a in np.meshgrid(us, vs))
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.c_[center[0] + c * gu - s * gv, center[1] + s * gu + c * gv,
                np.full(len(gu), top_z)]
    pu, pv = points_to_pixels(frame, pts)
    pix = pv * frame.width + pu
    _, first = np.unique(pix, return_index=True)  # one sample per pixel
    gu, gv, pu, pv = gu[first], gv[first], pu[first], pv[first]
    rgb = frame.rgb[pv, pu].astype(np.float64) / 255.0
    ref = np.asarray(top_rgb, dtype=np.float64)
    bright = rgb.sum(axis=1) / max(float(ref.sum()), 1e-6)
    chroma = rgb / np.maximum(rgb.sum(axis=1, keepdims=True), 1e-6)
    same = np.linalg.norm(chroma - ref / max(float(ref.sum()), 1e-6), axis=1) < CHROMA
    off = ~same | (np.abs(bright - 1.0) > SHADE)
    z = _pixel_heights(frame, pu, pv)
    hidden = z > top_z + max(HIDDEN, 3.0 * noise)  # NaN: not known to be hidden
    keep = off & ~hidden
    return np.c_[gu[keep], gv[keep]]


def has_seam(breaks: np.ndarray, width: float) -> bool:
    """Whether ``breaks`` (of a 2x4 footprint, :func:`top_face_breaks`) draw a line across
    its middle: the gap between two 2x2s. Breaks along an edge (a footprint a little off
    its brick) or all over (something else seen through) are no seam."""
    if len(breaks) == 0:
        return False
    along, across = breaks[:, 0], breaks[:, 1]
    mid = np.abs(along) <= SEAM_BAND
    if mid.sum() < SEAM_PIXELS or np.ptp(across[mid]) < min(SEAM_SPAN, width / 3):
        return False
    control = max(int((np.abs(along - d) <= SEAM_BAND).sum()) for d in (-CONTROL, CONTROL))
    return 2 * control <= int(mid.sum())


def interior_breaks(breaks: np.ndarray, length: float, width: float,
                    inset: float = INTERIOR) -> int:
    """How many ``breaks`` lie ``inset`` or more inside every edge of the footprint."""
    if len(breaks) == 0:
        return 0
    inside = ((np.abs(breaks[:, 0]) <= length / 2 - inset)
              & (np.abs(breaks[:, 1]) <= width / 2 - inset))
    return int(inside.sum())
