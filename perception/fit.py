"""Fitting one known footprint around a set of points, clear of forbidding evidence.

The footprint model (:mod:`perception.split`) covers a cluster greedily, one
rectangle at a time, choosing the smallest footprint that explains what each
step sees. A 2x4 half hidden under other bricks, or seen only by slivers of
its top and sides, then comes out as several 2x2 pieces. The issue's rule is
the *fewest* rectangles: two pieces whose points one 2x4 holds -- placed where
no lower point and no other object's top face shows through it -- are one
brick. This module answers the geometric half of that question::

    fit = fit_rect(xy, 0.0636, 0.0318, forbid_xy, angles=[yaw])
    fit.center, fit.yaw, fit.forbidden if fit else None

Pure numpy; the caller decides which points forbid (see ``split._merge``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from bt_clutter.perception.bricks import wrap_half_pi


@dataclass(frozen=True)
class Fit:
    """A placement of a ``length`` x ``width`` rectangle holding the points."""

    center: np.ndarray  # (2,) world xy
    yaw: float  # long axis, radians, in (-pi/2, pi/2]
    length: float
    width: float
    forbidden: int  # forbidding points inside it (shrunk by ``shrink``)
    spare: float  # footprint area the points leave empty, m² (tighter is likelier)


def _offsets(lo: float, hi: float, half: float, tolerance: float, steps: int) -> np.ndarray:
    """Centres along one axis at which ``[c - half, c + half]`` holds ``[lo, hi]``
    (within ``tolerance``): the middle, then evenly spread over the slack."""
    a, b = hi - half - tolerance, lo + half + tolerance
    if b < a:
        return np.zeros(0)
    mid = (a + b) / 2
    if b - a < 1e-4:
        return np.array([mid])
    return np.r_[mid, np.linspace(a, b, steps)]


def fit_rect(xy: np.ndarray, length: float, width: float, forbid: np.ndarray,
             angles: Iterable[float], *, tolerance: float = 0.0015, shrink: float = 0.003,
             max_forbidden: int = 1, steps: int = 7, outliers: int = 0) -> Fit | None:
    """The placement of a ``length`` x ``width`` rectangle, its long axis along one of
    ``angles`` or square to it, that holds every point of ``xy`` (within ``tolerance``) and the fewest
    ``forbid`` points more than ``shrink`` inside it; ``None`` when each placement
    holds more than ``max_forbidden`` of them. Up to ``outliers`` points at each end of
    each axis may lie outside (stray pixels). Among placements of one angle the one
    farthest from forbidding points wins (seen free space bounds a brick; the points
    say nothing more), the middle of the slack when none is near; among angles, the
    tightest fit."""
    pts = np.asarray(xy, float).reshape(-1, 2)
    bad = np.asarray(forbid, float).reshape(-1, 2)
    if len(pts) == 0:
        return None
    best: tuple[tuple[int, float], Fit] | None = None
    turns = (0.0,) if abs(length - width) < 1e-9 else (0.0, math.pi / 2)
    for angle in (a + t for a in angles for t in turns):
        c, s = math.cos(angle), math.sin(angle)
        rot = np.array([[c, -s], [s, c]])
        uv = pts @ rot  # columns: along ``angle``, across it
        k = min(outliers, (len(uv) - 1) // 2)
        srt = np.sort(uv, axis=0)
        lo, hi = srt[k], srt[len(uv) - 1 - k]
        spare = float(length * width - (hi[0] - lo[0]) * (hi[1] - lo[1]))
        us = _offsets(lo[0], hi[0], length / 2, tolerance, steps)
        vs = _offsets(lo[1], hi[1], width / 2, tolerance, steps)
        if len(us) == 0 or len(vs) == 0:
            continue
        buv = bad @ rot
        near = ((buv[:, 0] > lo[0] - length) & (buv[:, 0] < hi[0] + length)
                & (buv[:, 1] > lo[1] - width) & (buv[:, 1] < hi[1] + width))
        buv = buv[near]
        cu, cv = np.meshgrid(us, vs, indexing="ij")
        cu, cv = cu.ravel(), cv.ravel()  # the slack's middle first
        if len(buv):
            du = np.abs(buv[None, :, 0] - cu[:, None]) - length / 2
            dv = np.abs(buv[None, :, 1] - cv[:, None]) - width / 2
            counts = ((du < -shrink) & (dv < -shrink)).sum(1)
            # Among the clearest placements, the one farthest from forbidding evidence.
            clearance = np.maximum(du, dv).min(1)
            k = int(np.argmax(np.where(counts == counts.min(), clearance, -np.inf)))
        else:
            counts = np.zeros(len(cu), dtype=np.int64)
            k = 0  # the slack's middle
        key = (int(counts[k]), round(spare, 7))
        if best is not None and key >= best[0]:
            continue
        center = np.array([cu[k], cv[k]]) @ rot.T
        best = (key, Fit(center, wrap_half_pi(angle), length, width, int(counts[k]), spare))
    if best is None or best[1].forbidden > max_forbidden:
        return None
    return best[1]
