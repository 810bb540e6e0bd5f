"""A TableBelief built from ground-truth brick poses -- for primitive tests only.

Primitives must decide from perception; tests of their geometry and physics
need a belief that does not depend on the perception pipeline's accuracy, so
this helper samples each brick's visible top face from its true pose, like a
perfect depth camera looking straight down, and groups bricks into regions
with the thesis' rules (regions by gap, neighbours by contact, piled when one
lies on another).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.sparse.csgraph import connected_components

from bt_clutter.beliefs.table import Brick, Region, RegionState, TableBelief
from bt_clutter.domain.duplo import BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.domain.tabletop import TABLE_TOP_Z

SPACING = 0.003


def _top_points(spec: BrickSpec) -> np.ndarray:
    length, width, height = BRICK_SIZES[spec.size]
    us = np.arange(-length / 2 + SPACING / 2, length / 2, SPACING)
    vs = np.arange(-width / 2 + SPACING / 2, width / 2, SPACING)
    gu, gv = np.meshgrid(us, vs)
    c, s = math.cos(spec.yaw), math.sin(spec.yaw)
    x = spec.x + c * gu.ravel() - s * gv.ravel()
    y = spec.y + s * gu.ravel() + c * gv.ravel()
    z = np.full(x.shape, TABLE_TOP_Z + spec.z + height / 2)
    return np.c_[x, y, z]


def _wrap(yaw: float) -> float:
    y = math.fmod(yaw, math.pi)
    if y <= -math.pi / 2:
        y += math.pi
    elif y > math.pi / 2:
        y -= math.pi
    return y


def _min_gap(a: np.ndarray, b: np.ndarray) -> float:
    d = np.linalg.norm(a[:, None, :2] - b[None, :, :2], axis=-1)
    return float(d.min())


def truth_belief(specs: Sequence[BrickSpec], stamp: float = 0.0, region_gap: float = 0.02,
                 neighbour_gap: float = 0.01) -> TableBelief:
    clouds = [_top_points(s) for s in specs]
    n = len(specs)
    gaps = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(i + 1, n):
            gaps[i, j] = gaps[j, i] = _min_gap(clouds[i], clouds[j])
    # Regions: connected components at region_gap (scipy's, not perception's), numbered
    # in the order of their first brick.
    components = connected_components(gaps < region_gap, directed=False)[1] if n else []
    first: dict[int, int] = {}
    region_of = [first.setdefault(int(c), len(first)) for c in components]
    bricks = []
    for i, s in enumerate(specs):
        length, width, height = BRICK_SIZES[s.size]
        pts = clouds[i]
        top = TABLE_TOP_Z + s.z + height / 2
        bricks.append(Brick(
            id=i, region=region_of[i], points=pts,
            colors=np.tile(np.asarray(COLORS[s.color]), (len(pts), 1)),
            centroid=np.array([s.x, s.y, TABLE_TOP_Z + s.z]), yaw=_wrap(s.yaw),
            extent=np.array([length, width, top - TABLE_TOP_Z]), top_z=top,
            color=s.color, size=s.size,
            neighbours=int(sum(1 for j in range(n) if j != i and gaps[i, j] < neighbour_gap)),
        ))
    regions = []
    for k in range(len(first)):
        members = [b for b in bricks if b.region == k]
        pts = np.concatenate([b.points for b in members])
        if any(b.top_z - TABLE_TOP_Z > 1.5 * BRICK_SIZES["2x2"][2] for b in members):
            state = RegionState.PILED
        elif any(b.neighbours > 0 for b in members):
            state = RegionState.CLUTTERED
        else:
            state = RegionState.UNCLUTTERED
        regions.append(Region(id=k, state=state, brick_ids=[b.id for b in members],
                              bbox_min=pts.min(0), bbox_max=pts.max(0), points=pts))
    cloud = np.concatenate(clouds) if clouds else np.zeros((0, 3))
    return TableBelief(stamp=stamp, table_z=TABLE_TOP_Z, bricks=bricks, regions=regions, cloud=cloud)


def run(primitive, robot, plan):
    """Drive a primitive's execution to the end; return its outcome (test helper)."""
    gen = primitive.execute(robot, plan)
    try:
        while True:
            next(gen)
    except StopIteration as done:
        return done.value
