"""Hand-made tabletop clouds for unit tests: bricks as grids of top-face points.

A perfect camera looking straight down sees each brick's top face; ``side``
adds its four side faces too (as the head camera partly does). Beliefs built
here put every brick in one region: tests of grasps and of splitting do not
depend on the region step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from bt_clutter.beliefs.table import Brick, Region, RegionState, TableBelief
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES, COLORS

SPACING = 0.003


def _grid(span: float, spacing: float) -> np.ndarray:
    """Samples across ``span``, symmetric about 0, about ``spacing`` apart, inside it."""
    n = max(2, round(span / spacing))
    return (np.arange(n) + 0.5) / n * span - span / 2


def face_points(size: str, x: float, y: float, yaw: float, level: int = 0,
                spacing: float = SPACING, side: bool = False) -> np.ndarray:
    """Top-face points (and optionally side faces) of a brick lying on ``level`` bricks."""
    length, width, height = BRICK_SIZES[size]
    us = _grid(length, spacing)
    vs = _grid(width, spacing)
    gu, gv = np.meshgrid(us, vs)
    top = height * (level + 1)
    loc = [np.c_[gu.ravel(), gv.ravel(), np.full(gu.size, top)]]
    if side:
        zs = np.arange(level * height + spacing, top, spacing)
        for u in (-length / 2, length / 2):
            gv2, gz = np.meshgrid(vs, zs)
            loc.append(np.c_[np.full(gv2.size, u), gv2.ravel(), gz.ravel()])
        for v in (-width / 2, width / 2):
            gu2, gz = np.meshgrid(us, zs)
            loc.append(np.c_[gu2.ravel(), np.full(gu2.size, v), gz.ravel()])
    pts = np.concatenate(loc)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.c_[x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1], pts[:, 2]]


def make_brick(i: int, size: str, x: float, y: float, yaw: float = 0.0, color: str = "red",
               level: int = 0, points: np.ndarray | None = None, region: int = 0) -> Brick:
    length, width, height = BRICK_SIZES[size]
    pts = face_points(size, x, y, yaw, level) if points is None else points
    top = float(pts[:, 2].max())
    return Brick(id=i, region=region, points=pts,
                 colors=np.tile(np.asarray(COLORS[color]), (len(pts), 1)),
                 centroid=np.array([x, y, top - BRICK_HEIGHT / 2]), yaw=yaw,
                 extent=np.array([length, width, top]), top_z=top, color=color, size=size,
                 bbox_min=pts.min(0), bbox_max=pts.max(0))


def make_belief(bricks: Sequence[Brick], extra: np.ndarray | None = None,
                state: RegionState = RegionState.CLUTTERED) -> TableBelief:
    """All bricks in region 0; ``extra`` points (fragments) join the cloud too."""
    parts = [b.points for b in bricks] + ([extra] if extra is not None else [])
    cloud = np.concatenate(parts) if parts else np.zeros((0, 3))
    region = Region(id=0, state=state, brick_ids=[b.id for b in bricks],
                    bbox_min=cloud.min(0), bbox_max=cloud.max(0), points=cloud)
    return TableBelief(stamp=0.0, table_z=0.0, bricks=list(bricks), regions=[region], cloud=cloud)


def table_points(footprints: Sequence[tuple[str, float, float, float]], margin: float = 0.04,
                 spacing: float = SPACING, clearance: float = 0.0005) -> np.ndarray:
    """The table seen around bricks ``(size, x, y, yaw)``: a grid at z = 0 outside their
    footprints (grown by ``clearance``), ``margin`` beyond them."""
    corners = []
    for size, x, y, yaw in footprints:
        length, width, _ = BRICK_SIZES[size]
        c, s = math.cos(yaw), math.sin(yaw)
        for u, v in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            corners.append((x + c * u * length / 2 - s * v * width / 2,
                            y + s * u * length / 2 + c * v * width / 2))
    lo, hi = np.min(corners, 0) - margin, np.max(corners, 0) + margin
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], spacing), np.arange(lo[1], hi[1], spacing))
    pts = np.c_[gx.ravel(), gy.ravel(), np.zeros(gx.size)]
    keep = np.ones(len(pts), dtype=bool)
    for size, x, y, yaw in footprints:
        length, width, _ = BRICK_SIZES[size]
        c, s = math.cos(yaw), math.sin(yaw)
        rx, ry = pts[:, 0] - x, pts[:, 1] - y
        u, v = rx * c + ry * s, -rx * s + ry * c
        keep &= ~((np.abs(u) <= length / 2 + clearance) & (np.abs(v) <= width / 2 + clearance))
    return pts[keep]
