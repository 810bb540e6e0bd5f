"""A piled brick rests on something: a half-hidden 2x2 under it may be a 2x4.

From above, a 2x4 half covered by a brick lying on it shows one 2x2's worth of
top face, so the footprint model (:mod:`perception.split`) calls it a 2x2:
the smallest footprint that explains what is seen. Gravity says more: a brick
one layer up needs at least half its footprint over bricks one layer down.
When the bricks perceived below a piled brick hold up less than that, a 2x2
among them that could extend under it -- as the other half of a 2x4, into
space the camera cannot see (the extension holds no lower point: no table,
no lower brick) and that no other brick of its layer occupies -- is a 2x4, when that
makes the piled brick supported (an extension that still leaves it unsupported is no
evidence: something unseen holds it up)::

    upgrades = support_upgrades(bricks, lower_points, table_z)   # brick index -> footprint
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES
from bt_clutter.perception.table import passthrough

# A brick's bottom is within this of a lower brick's top when it rests on it (m).
REST_TOLERANCE = 0.006
# Under this share of its footprint over bricks below, a piled brick is unsupported.
MIN_SUPPORT = 0.5
# Lower points this far inside an extension show it is not there (m).
SHRINK = 0.003
# Points this much lower than a brick's top lie below it (m).
LOWER_BY = 0.006
# An extension may overlap a same-layer brick's footprint by this share at most.
MAX_OVERLAP = 0.1

L4, W = BRICK_SIZES["2x4"][0], BRICK_SIZES["2x4"][1]


@dataclass(frozen=True)
class Footprint:
    """A perceived brick as this rule sees it."""

    center: np.ndarray  # (2,)
    yaw: float
    length: float
    width: float
    top: float  # z of its top face
    size: str


def _grid(f: Footprint, n: int = 7) -> np.ndarray:
    g = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    gu, gv = np.meshgrid(g * f.length / 2, g * f.width / 2)
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    return np.c_[f.center[0] + c * gu.ravel() - s * gv.ravel(),
                 f.center[1] + s * gu.ravel() + c * gv.ravel()]


def _inside(xy: np.ndarray, f: Footprint, shrink: float = 0.0) -> np.ndarray:
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    rel = xy - f.center
    u, v = rel[:, 0] * c + rel[:, 1] * s, -rel[:, 0] * s + rel[:, 1] * c
    return (np.abs(u) <= f.length / 2 - shrink) & (np.abs(v) <= f.width / 2 - shrink)


def support(piled: Footprint, below: Sequence[Footprint]) -> float:
    """Share of ``piled``'s footprint over the footprints ``below``."""
    pts = _grid(piled)
    held = np.zeros(len(pts), dtype=bool)
    for f in below:
        held |= _inside(pts, f)
    return float(held.mean())


def _extensions(f: Footprint) -> list[Footprint]:
    """The four 2x4 footprints a 2x2 could be one half of."""
    out = []
    for turn in (0.0, math.pi / 2):
        yaw = f.yaw + turn
        d = np.array([math.cos(yaw), math.sin(yaw)])
        for sign in (1, -1):
            out.append(Footprint(f.center + sign * d * (L4 - W) / 2, yaw, L4, W, f.top, "2x4"))
    return out


def support_upgrades(bricks: Sequence[Footprint], lower_points: np.ndarray,
                     table_z: float) -> dict[int, Footprint]:
    """2x2 bricks (by index) that are 2x4s holding up a piled brick, with their footprints.

    ``lower_points``: every point of the region and the table around it (free or lower
    evidence for an extension); ``table_z``: the fitted table plane's height (a brick
    whose bottom is within half a brick of it lies on the table).
    """
    pts = np.asarray(lower_points, float).reshape(-1, 3)
    out: dict[int, Footprint] = {}
    current = list(bricks)
    for i, piled in enumerate(bricks):
        bottom = piled.top - BRICK_HEIGHT
        if bottom < table_z + BRICK_HEIGHT / 2:
            continue  # on the table
        layer = [j for j, f in enumerate(current)
                 if j != i and abs(f.top - bottom) <= REST_TOLERANCE]
        below = [current[j] for j in layer]
        base = support(piled, below)
        if base >= MIN_SUPPORT:
            continue
        best: tuple[float, int, Footprint] | None = None
        for j in layer:
            f = current[j]
            if f.size != "2x2" or j in out:
                continue
            for ext in _extensions(f):
                if not _valid(ext, j, layer, current, pts):
                    continue
                gain = support(piled, [ext if k == j else current[k] for k in layer])
                if gain >= MIN_SUPPORT and (best is None or gain > best[0]):
                    best = (gain, j, ext)
        if best is not None:
            out[best[1]] = best[2]
            current[best[1]] = best[2]
    return out


def _valid(ext: Footprint, j: int, layer: Sequence[int], bricks: Sequence[Footprint],
           pts: np.ndarray) -> bool:
    """No lower point inside the extension and no other brick of its layer there."""
    # Only points in the extension's bounding box can be inside it (|x| <= |u| + |v|):
    # cut them first instead of rotating the region's every point.
    reach = (ext.length + ext.width) / 2 + 1e-3
    near = pts[passthrough(pts, ext.center - reach, ext.center + reach)]
    lower = near[near[:, 2] < ext.top - LOWER_BY]
    if len(lower) and _inside(lower[:, :2], ext, SHRINK).any():
        return False
    grid = _grid(ext)
    return all(k == j or _inside(grid, bricks[k]).mean() <= MAX_OVERLAP for k in layer)
