"""The geometry of tabletop brick scenes, and the checks every scene must pass.

Footprints are oriented rectangles in the table plane (:func:`footprint`);
two bricks overlap when their footprints come closer than a clearance
(separating axes: :func:`footprint_gap`, negative inside each other) and
their height intervals overlap; a piled brick rests on bricks one level below
(:func:`level`) covering :data:`MIN_SUPPORT` of its footprint
(:func:`support_fraction`). The thesis' *occupancy density* is bricks per m²
of the footprints' bounding box (:func:`occupancy_density`).
:func:`validate_bricks` lists everything wrong with a scene; the generators
(:mod:`bt_clutter.sim.scenes`) and the scene files
(:mod:`bt_clutter.sim.scene_file`) both use it.

Conventions: ``BrickSpec.z`` is the brick centre's height above the table top
(a brick on the table has ``z = height / 2``); ``yaw`` is in radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.domain.tabletop import (
    REACH_RADIUS,
    ROBOT_BASE_XYZ,
    TABLE_CENTER_XY,
    TABLE_HALF_EXTENTS,
)

# Gap kept between neighbouring bricks so bodies never start interpenetrating (m).
# The most bricks a scene may hold (listed or generated). The reachable scene area
# (0.30 x 0.40 m) holds about 120 bricks side by side, piles 3 high at most; the
# thesis' scenes have 18-36. The bound keeps every check of a file (pairs of bricks)
# and every generator run short.
MAX_SCENE_BRICKS = 100
# A generated scene's bounds (scene files' ``generate:``): packing time grows faster than
# the number of bricks (40 at 900 bricks/m²: about 7 s on this project's machine; 100 at
# 857.1: a minute), and beyond the thesis' densest scenes (857.1) it climbs steeply
# (30 bricks at 1000: 38 s).
MAX_GENERATED_BRICKS = 40
MAX_GENERATED_DENSITY = 900.0
CLEARANCE = 0.001
# Footprints this far into each other still count as touching, not overlapping (m):
# bricks written edge to edge (two 2x2 centres 31.8 mm apart) touch to rounding error.
CONTACT_TOLERANCE = 0.0005
# Touching bricks start this far apart in the physics (m), not interpenetrating.
SPAWN_GAP = 0.0002
# Tolerances when checking that a brick rests on something (m).
Z_TOLERANCE = 0.002
# A piled brick must have at least this fraction of its footprint over bricks below.
MIN_SUPPORT = 0.6


# --------------------------------------------------------------------------- geometry


def half_extents(brick: BrickSpec) -> tuple[float, float]:
    """Half length and half width of a brick's footprint."""
    length, width, _ = BRICK_SIZES[brick.size]
    return length / 2.0, width / 2.0


def footprint(brick: BrickSpec) -> np.ndarray:
    """The 4 corners (4x2, counter-clockwise) of the brick's footprint in the world XY plane."""
    hl, hw = half_extents(brick)
    c, s = math.cos(brick.yaw), math.sin(brick.yaw)
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([brick.x, brick.y])


def xy_extents(brick: BrickSpec) -> tuple[float, float]:
    """Half sizes of the axis-aligned box around the footprint."""
    hl, hw = half_extents(brick)
    c, s = abs(math.cos(brick.yaw)), abs(math.sin(brick.yaw))
    return hl * c + hw * s, hl * s + hw * c


def rectangle_gaps(ca: np.ndarray, ya: np.ndarray, ha: np.ndarray,
          cb: np.ndarray, yb: np.ndarray, hb: np.ndarray) -> np.ndarray:
    """Separating-axis gap between oriented rectangles, broadcast over leading dims.

    ``c*`` centres (...,2), ``y*`` yaws (...), ``h*`` half extents (...,2).
    The result is the largest separation along any of the 4 candidate axes:
    negative when the rectangles overlap, otherwise a lower bound of their
    distance (exact when the closest features are parallel edges).
    """
    ua = np.stack([np.stack([np.cos(ya), np.sin(ya)], -1),
                   np.stack([-np.sin(ya), np.cos(ya)], -1)], -2)  # (...,2 axes,2)
    ub = np.stack([np.stack([np.cos(yb), np.sin(yb)], -1),
                   np.stack([-np.sin(yb), np.cos(yb)], -1)], -2)
    ua, ub = np.broadcast_arrays(ua, ub)
    axes = np.concatenate([ua, ub], axis=-2)  # (...,4,2)
    d = (cb - ca)[..., None, :]
    dist = np.abs(np.sum(d * axes, -1))  # (...,4)
    ra = np.sum(ha[..., None, :] * np.abs(np.einsum("...kj,...ij->...ki", axes, ua)), -1)
    rb = np.sum(hb[..., None, :] * np.abs(np.einsum("...kj,...ij->...ki", axes, ub)), -1)
    return np.max(dist - ra - rb, axis=-1)


def footprint_gap(a: BrickSpec, b: BrickSpec) -> float:
    """Gap between two footprints (negative when they overlap), see :func:`rectangle_gaps`."""
    return float(rectangle_gaps(np.array([a.x, a.y]), np.array(a.yaw), np.array(half_extents(a)),
                       np.array([b.x, b.y]), np.array(b.yaw), np.array(half_extents(b))))


def z_overlap(a: BrickSpec, b: BrickSpec, tolerance: float = Z_TOLERANCE) -> bool:
    """Whether the two bricks' height intervals overlap by more than ``tolerance``."""
    ha = BRICK_SIZES[a.size][2] / 2.0
    hb = BRICK_SIZES[b.size][2] / 2.0
    return min(a.z + ha, b.z + hb) - max(a.z - ha, b.z - hb) > tolerance


def overlaps(a: BrickSpec, b: BrickSpec, clearance: float = 0.0) -> bool:
    """Whether two bricks intersect in 3-D (footprints closer than ``clearance`` and
    height intervals overlapping). Bricks stacked on each other do not overlap."""
    return z_overlap(a, b) and footprint_gap(a, b) < clearance


def bounding_box(bricks: Sequence[BrickSpec]) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` of all footprints."""
    if not bricks:
        raise ValueError("no bricks")
    pts = np.concatenate([footprint(b) for b in bricks])
    (xmin, ymin), (xmax, ymax) = pts.min(0), pts.max(0)
    return float(xmin), float(ymin), float(xmax), float(ymax)


def occupancy_density(bricks: Sequence[BrickSpec]) -> float:
    """Thesis occupancy density: bricks per m² of the footprints' bounding box."""
    xmin, ymin, xmax, ymax = bounding_box(bricks)
    return len(bricks) / max((xmax - xmin) * (ymax - ymin), 1e-12)


def level(brick: BrickSpec) -> int:
    """0 for a brick on the table, 1 for one on a table brick, and so on."""
    return max(0, round((brick.z - BRICK_HEIGHT / 2.0) / BRICK_HEIGHT))


def piled_count(bricks: Sequence[BrickSpec]) -> int:
    """How many bricks rest on other bricks rather than on the table."""
    return sum(1 for b in bricks if level(b) > 0)


def support_fraction(brick: BrickSpec, below: Sequence[BrickSpec], samples: int = 9) -> float:
    """Fraction of ``brick``'s footprint that lies over the footprints of ``below``."""
    if not below:
        return 0.0
    hl, hw = half_extents(brick)
    u = (np.arange(samples) + 0.5) / samples * 2.0 - 1.0
    gx, gy = np.meshgrid(u * hl, u * hw)
    c, s = math.cos(brick.yaw), math.sin(brick.yaw)
    px = brick.x + c * gx.ravel() - s * gy.ravel()
    py = brick.y + s * gx.ravel() + c * gy.ravel()
    inside = np.zeros(px.shape, dtype=bool)
    for b in below:
        bl, bw = half_extents(b)
        cb, sb = math.cos(b.yaw), math.sin(b.yaw)
        dx, dy = px - b.x, py - b.y
        lx, ly = cb * dx + sb * dy, -sb * dx + cb * dy
        inside |= (np.abs(lx) <= bl + 1e-9) & (np.abs(ly) <= bw + 1e-9)
    return float(inside.mean())


# --------------------------------------------------------------------------- validation


@dataclass(frozen=True)
class SceneProblem:
    """One thing wrong with a scene: which bricks (indices) and what."""

    bricks: tuple[int, ...]
    message: str


def separate_touching(bricks: Sequence[BrickSpec], hair: float = SPAWN_GAP,
                      rounds: int = 4) -> list[BrickSpec]:
    """The bricks with every pair closer than ``hair`` at overlapping heights moved apart
    to ``hair`` (the later one, along the line between their centres): a scene file
    may place bricks edge to edge, within :data:`CONTACT_TOLERANCE` into each other,
    and the physics starts them a hair apart rather than interpenetrating."""
    out = list(bricks)
    for _ in range(rounds):
        moved = False
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                a, b = out[i], out[j]
                if not z_overlap(a, b):
                    continue
                gap = footprint_gap(a, b)
                if gap >= hair - 1e-9:
                    continue
                d = np.array([b.x - a.x, b.y - a.y])
                norm = float(np.linalg.norm(d))
                if norm < 1e-9:
                    continue  # the same spot: an overlap, validation reports it
                step = (hair - gap) * d / norm
                out[j] = replace(b, x=b.x + float(step[0]), y=b.y + float(step[1]))
                moved = True
        if not moved:
            break
    return out


def validate_bricks(bricks: Sequence[BrickSpec], *, clearance: float = 0.0,
                    table_center: tuple[float, float] = TABLE_CENTER_XY,
                    table_half_extents: tuple[float, float] = TABLE_HALF_EXTENTS,
                    name: Callable[[int], str] = lambda i: f"brick {i}",
                    contact_tolerance: float = CONTACT_TOLERANCE,
                    ) -> list[SceneProblem]:
    """Every problem of a scene: unknown size/colour, off the table, overlapping,
    floating or sunk into the table. Bricks in contact (footprints up to
    ``contact_tolerance`` into each other: edge to edge, as a person writes them)
    do not overlap. Shared by the generators' tests and the scene
    file loader, which names bricks by their line (``name(i)`` words the messages)
    and turns the indices into file positions."""
    problems: list[SceneProblem] = []
    known = []
    for i, b in enumerate(bricks):
        if b.size not in BRICK_SIZES:
            problems.append(SceneProblem((i,), f"{name(i)} has an unknown size {b.size!r}"))
            continue
        if b.color not in COLORS:
            problems.append(SceneProblem((i,), f"{name(i)} has an unknown colour {b.color!r}"))
        known.append(i)
    clashing: set[int] = set()
    # Identical bricks (a copied line) are one problem with a count, not one per pair.
    by_pose: dict[tuple[object, ...], list[int]] = {}
    for i in known:
        b = bricks[i]
        by_pose.setdefault((b.size, round(b.x, 4), round(b.y, 4), round(b.z, 4),
                            round(b.yaw, 3)), []).append(i)
    for same in by_pose.values():
        if len(same) > 1:
            clashing.update(same)
            others = ", ".join(name(j) for j in same[1:4]) + (", ..." if len(same) > 4 else "")
            problems.append(SceneProblem(
                (same[0], same[1]), f"{name(same[0])} is listed {len(same)} times (the same "
                                    f"size and pose: {others})"))
    distinct = [same[0] for same in by_pose.values()]
    tx, ty = table_center
    thx, thy = table_half_extents
    for i in distinct:  # a copied brick's other problems once, at its first line
        b = bricks[i]
        pts = footprint(b)
        if (pts[:, 0].min() < tx - thx or pts[:, 0].max() > tx + thx
                or pts[:, 1].min() < ty - thy or pts[:, 1].max() > ty + thy):
            problems.append(SceneProblem(
                (i,), f"{name(i)} (x={b.x:.3f}, y={b.y:.3f}) is off the table (the table top spans "
                      f"x {tx - thx:.2f}..{tx + thx:.2f}, y {ty - thy:.2f}..{ty + thy:.2f} m)"))
        elif math.hypot(b.x - ROBOT_BASE_XYZ[0], b.y - ROBOT_BASE_XYZ[1]) > REACH_RADIUS:
            # the world counts such a brick lost from the start (sim/tabletop.py)
            problems.append(SceneProblem(
                (i,), f"{name(i)} (x={b.x:.3f}, y={b.y:.3f}) is out of the arm's reach "
                      f"(at most {REACH_RADIUS:.2f} m from the robot base)"))
    # One message per brick, naming the earlier bricks it overlaps: at most one line per
    # brick whatever the file (every brick of a heap overlapping every other included).
    for n, j in enumerate(distinct):
        hits = [i for i in distinct[:n] if overlaps(bricks[i], bricks[j],
                                                    clearance - contact_tolerance)]
        if not hits:
            continue
        i = hits[0]
        clashing.update((j, *hits))
        extra = len(hits) - 1
        more = (f"; it also overlaps {extra} other earlier brick{'s' if extra > 1 else ''}"
                if extra else "")
        problems.append(SceneProblem(
            (i, j), f"{name(i)} and {name(j)} overlap (footprints "
                    f"{-footprint_gap(bricks[i], bricks[j]) * 1000:.1f} mm into each other at "
                    f"overlapping heights){more}"))
    for i in known:
        if i in clashing:  # already reported; its support is moot
            continue
        b = bricks[i]
        half_h = BRICK_SIZES[b.size][2] / 2.0
        bottom = b.z - half_h
        if abs(bottom) <= Z_TOLERANCE:
            continue
        if bottom < 0:
            problems.append(SceneProblem(
                (i,), f"{name(i)} is {-bottom * 1000:.1f} mm into the table (z={b.z:.4f}; "
                      f"a brick on the table has z={half_h:.4f})"))
            continue
        below = [bricks[j] for j in known if j != i
                 and abs(bricks[j].z + BRICK_SIZES[bricks[j].size][2] / 2.0 - bottom) <= Z_TOLERANCE
                 and footprint_gap(bricks[j], b) < 0.0]
        if not below:
            problems.append(SceneProblem(
                (i,), f"{name(i)} floats: its bottom is {bottom * 1000:.1f} mm above the table "
                      f"and no brick top is there to rest on"))
        elif support_fraction(b, below) < 0.5:
            problems.append(SceneProblem(
                (i,), f"{name(i)} is barely supported: under half of its footprint rests on "
                      f"the bricks below it"))
    return problems
