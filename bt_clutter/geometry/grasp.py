"""Grasp feasibility from the cloud: can the fingers take a brick without touching another?

A top-down parallel grasp needs room for both fingers beside the brick. The
hand descends vertically with the fingers opened to ``opening`` (the gap
between their inner faces) and closes across the brick's short side. The
grasp is feasible when no point of another object lies in what the fingers
sweep (:func:`finger_volume_mask`):

* each finger's *column*: its pad footprint (``pad_width`` along the brick,
  ``pad_depth`` thick, inner face ``opening / 2`` from the grasp centre), from
  the fingertips' height at the grasp up -- the vertical approach passes
  through all of it, so "the approach path is clear" and "the fingertip boxes
  at the grasp pose hold no points" are one test;
* the *closing gap* between the brick's side and each finger's inner face,
  which the pad sweeps when the fingers close (a neighbour there would be
  grasped too);

and nothing lies on the brick itself (:func:`covered_mask`; lifting it would
lift what rests on it). A brick with a feasible grasp is *pickable*, whatever
its region's state (thesis 2.3 perturbs every cluttered region; this test
tells which bricks of such a region a gripper can already take)::

    grasps = pickable_bricks(belief, PANDA_HAND)       # brick id -> best Grasp
    verdicts = brick_grasps(belief, belief.bricks[0], PANDA_HAND)
    [(v.grasp.yaw, v.feasible, v.reason) for v in verdicts]

The three per-grasp functions are the definitions; :func:`check_grasps` computes
all of a brick's grasps at once with the same arithmetic (what the planner calls,
thousands of times per ranking) and is tested bit for bit against them.

Everything is pure: the belief's points and the gripper geometry
(:class:`~bt_clutter.domain.gripper.GripperGeometry`, passed in) only.
Frame: ``a`` is the hand's pad-width axis ``(cos yaw, sin yaw)`` (a brick's
long axis when ``yaw`` is its yaw), ``c`` the closing axis ``(-sin yaw, cos yaw)``,
as the robot turns its hand (``sim.panda``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from bt_clutter.beliefs.table import Brick, TableBelief
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES, BRICK_WIDTH
from bt_clutter.domain.gripper import GripperGeometry
from bt_clutter.domain.vectors import Point
from bt_clutter.geometry.footprints import is_oversize

# Gaps between the fingers' inner faces tried during the approach, widest first:
# a wide opening tolerates pose errors, a narrow one fits between close neighbours.
# 31.8 mm bricks leave 8.1 / 5.1 / 3.1 mm of slack on each side.
OPENINGS = (0.048, 0.042, 0.038)
# Fingertips this far above the brick's bottom at the grasp (as ``panda.pick_drop``).
FINGER_CLEARANCE = 0.004
# Points below the fingertips plus this are the table or the layer below: not obstacles.
Z_TOLERANCE = 0.002
# Obstacle points must stay this far (horizontally) outside the finger volumes.
MARGIN = 0.002
# A point this far above a brick's top, over its footprint, lies on the brick.
COVER_TOLERANCE = 0.006
# The footprint tested for "covered" is shrunk by this on every side (edge noise).
COVER_SHRINK = 0.004
# Points within this distance (xy) of a brick's centre can matter to its grasp.
NEAR_RADIUS = 0.09
# A brick's top face: its points this close to its highest point.
TOP_FACE_DEPTH = 0.005
# An end grasp needs at least this many of the brick's top-face points under the pads.
MIN_PAD_POINTS = 6


@dataclass(frozen=True)
class Grasp:
    """One top-down grasp: where the fingers go and how wide they open."""

    brick: int  # brick id in the belief
    xy: np.ndarray  # (2,) centre between the fingers (world)
    yaw: float  # hand yaw: fingers close along (-sin yaw, cos yaw)
    tip_z: float  # fingertip height at the grasp (world)
    opening: float  # gap between the fingers' inner faces during the approach
    clearance: float = math.inf  # horizontal room between the finger volumes and any obstacle
    offset: float = 0.0  # along the brick's axis from its centre (end grasps of a 2x4)


@dataclass(frozen=True)
class GraspVerdict:
    """A candidate grasp and whether it is feasible (``reason`` says why not)."""

    grasp: Grasp
    feasible: bool
    reason: str = ""  # "" | "brick too wide" | "fingers blocked" | "covered" | "merged bricks"
    blocking: int = 0  # obstacle points in the finger volumes


def local_coords(points: np.ndarray, center_xy: Point, yaw: float) -> np.ndarray:
    """(N, 2) coordinates (along ``a``, along ``c``) of ``points`` about ``center_xy``."""
    xy = np.atleast_2d(np.asarray(points, dtype=float))
    center = np.asarray(center_xy, dtype=float)[:2]
    return np.stack(_local_uv(xy, center[:, None], math.cos(yaw), math.sin(yaw)), axis=1)


def _local_uv(points: np.ndarray, center: np.ndarray, ca: float | np.ndarray,
              sa: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`local_coords` as two arrays, about centres ``center`` (2, ...) turned by
    ``(cos, sin)`` (broadcast: several poses at once, no stacking -- the grasp test runs
    it thousands of times on a few hundred points)."""
    rx, ry = points[:, 0] - center[0], points[:, 1] - center[1]
    return rx * ca + ry * sa, -rx * sa + ry * ca


def finger_volume_mask(points: np.ndarray, grasp: Grasp, gripper: GripperGeometry, *,
                       inner_half: float, margin: float = MARGIN,
                       z_tolerance: float = Z_TOLERANCE) -> np.ndarray:
    """Which ``points`` lie in what the fingers sweep: the closing gap and the finger
    columns from ``inner_half`` (the brick's half width) out to the fingers' outer
    faces, over the pads' width, above the fingertips (both sides)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) == 0:
        return np.zeros(0, dtype=bool)
    loc = local_coords(pts, grasp.xy, grasp.yaw)
    outer = grasp.opening / 2.0 + gripper.pad_depth + margin
    across = np.abs(loc[:, 1])
    result: np.ndarray = ((pts[:, 2] > grasp.tip_z + z_tolerance)
                          & (np.abs(loc[:, 0]) <= gripper.pad_width / 2.0 + margin)
                          & (across >= inner_half) & (across <= outer))
    return result


def finger_clearance(points: np.ndarray, grasp: Grasp, gripper: GripperGeometry, *,
                     inner_half: float, z_tolerance: float = Z_TOLERANCE) -> float:
    """Smallest horizontal distance from the swept finger volumes to a point above the
    fingertips (0 when one is inside; inf when none is above them)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[pts[:, 2] > grasp.tip_z + z_tolerance] if len(pts) else pts
    if len(pts) == 0:
        return math.inf
    loc = local_coords(pts, grasp.xy, grasp.yaw)
    outer = grasp.opening / 2.0 + gripper.pad_depth
    da = np.maximum(np.abs(loc[:, 0]) - gripper.pad_width / 2.0, 0.0)
    across = np.abs(loc[:, 1])
    dc = np.maximum(np.maximum(inner_half - across, across - outer), 0.0)
    return float(np.min(np.hypot(da, dc)))


def covered_mask(points: np.ndarray, center_xy: Point, yaw: float,
                 footprint: tuple[float, float], top_z: float, *,
                 tolerance: float = COVER_TOLERANCE, shrink: float = COVER_SHRINK) -> np.ndarray:
    """Which ``points`` lie on top of a brick: over its footprint (``(length, width)``,
    shrunk by ``shrink``), higher than its top plus ``tolerance``."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) == 0:
        return np.zeros(0, dtype=bool)
    loc = local_coords(pts, center_xy, yaw)
    result: np.ndarray = ((pts[:, 2] > top_z + tolerance)
                          & (np.abs(loc[:, 0]) <= footprint[0] / 2.0 - shrink)
                          & (np.abs(loc[:, 1]) <= footprint[1] / 2.0 - shrink))
    return result


def check_grasp(obstacles: np.ndarray, grasp: Grasp, gripper: GripperGeometry, *,
                brick_width: float = BRICK_WIDTH, footprint: tuple[float, float] | None = None,
                top_z: float | None = None, margin: float = MARGIN) -> GraspVerdict:
    """Is ``grasp`` feasible among ``obstacles`` (points of every *other* object)?

    ``brick_width`` is what the fingers close across; ``footprint`` and ``top_z``
    (both or neither) enable the test that nothing lies on the brick.
    """
    return check_grasps(obstacles, [grasp], gripper, brick_width=brick_width,
                        footprint=footprint, top_z=top_z, margin=margin)[0]


def check_grasps(obstacles: np.ndarray, grasps: Sequence[Grasp], gripper: GripperGeometry, *,
                 brick_width: float = BRICK_WIDTH, footprint: tuple[float, float] | None = None,
                 top_z: float | None = None, margin: float = MARGIN) -> list[GraspVerdict]:
    """:func:`check_grasp` of each of ``grasps`` (one brick's: one fingertip height), in
    one pass.

    A brick's grasps try a few poses, each with several openings: the obstacles'
    hand-frame coordinates and the covered test are computed once per pose, the
    finger tests for every grasp at once (the same arithmetic, point by point, as
    :func:`finger_volume_mask`, :func:`finger_clearance` and :func:`covered_mask`).
    """
    if any(g.tip_z != grasps[0].tip_z for g in grasps):
        raise ValueError("check_grasps: grasps must share their fingertip height")
    fits = [not (g.opening > gripper.max_opening + 1e-9 or brick_width + 2 * margin > g.opening)
            for g in grasps]
    out: list[GraspVerdict | None] = [None if ok else GraspVerdict(g, False, "brick too wide")
                                      for g, ok in zip(grasps, fits, strict=True)]
    tried = [g for g, ok in zip(grasps, fits, strict=True) if ok]
    if not tried:
        return [v for v in out if v is not None]
    poses: dict[tuple[float, float, float], int] = {}
    pose = np.array([poses.setdefault((float(g.xy[0]), float(g.xy[1]), g.yaw), len(poses))
                     for g in tried])
    pts = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    inner = brick_width / 2.0
    frame = np.array([(x, y, math.cos(yaw), math.sin(yaw)) for x, y, yaw in poses])
    u, v = _local_uv(pts, frame[:, :2].T[..., None], frame[:, 2:3], frame[:, 3:])
    along, across = np.abs(u), np.abs(v)  # (poses, points)
    above = pts[:, 2] > tried[0].tip_z + Z_TOLERANCE
    if footprint is not None and top_z is not None:
        covered = ((pts[:, 2] > top_z + COVER_TOLERANCE)
                   & (along <= footprint[0] / 2.0 - COVER_SHRINK)
                   & (across <= footprint[1] / 2.0 - COVER_SHRINK)).any(axis=1)[pose]
    else:
        covered = np.zeros(len(tried), dtype=bool)
    # Finger volumes (margin added) of each grasp: (grasps, points).
    outer = np.array([g.opening / 2.0 + gripper.pad_depth + margin for g in tried])
    beside = above & (along <= gripper.pad_width / 2.0 + margin) & (across >= inner)
    blocked = (beside[pose] & (across[pose] <= outer[:, None])).sum(axis=1).tolist()
    # Clearance: distance from the volumes (no margin) to the points above the fingertips.
    if above.any():
        up = across[:, above][pose]
        da = np.maximum(along[:, above] - gripper.pad_width / 2.0, 0.0)[pose]
        bare = np.array([g.opening / 2.0 + gripper.pad_depth for g in tried])
        dc = np.maximum(np.maximum(inner - up, up - bare[:, None]), 0.0)
        clearances = np.min(np.hypot(da, dc), axis=1).tolist()
    else:
        clearances = [math.inf] * len(tried)
    verdicts = iter(_verdict(Grasp(g.brick, g.xy, g.yaw, g.tip_z, g.opening, c, g.offset),
                             bool(cov), n)
                    for g, c, cov, n in zip(tried, clearances, covered, blocked, strict=True))
    return [v if v is not None else next(verdicts) for v in out]


def _verdict(grasp: Grasp, covered: bool, blocking: int) -> GraspVerdict:
    if covered:
        return GraspVerdict(grasp, False, "covered")
    if blocking:
        return GraspVerdict(grasp, False, "fingers blocked", blocking)
    return GraspVerdict(grasp, True)


# --------------------------------------------------------------------------- bricks of a belief


def top_face_center(brick: Brick, depth: float = TOP_FACE_DEPTH) -> np.ndarray:
    """(x, y) of the brick's visible top face (side faces pull the centroid to the camera)."""
    pts = np.asarray(brick.points, dtype=float).reshape(-1, 3)
    if len(pts):
        top = pts[pts[:, 2] >= brick.top_z - depth]
        if len(top) >= 3:
            result: np.ndarray = top[:, :2].mean(axis=0)
            return result
    return np.asarray(brick.centroid, dtype=float)[:2]


def grasp_yaws(brick: Brick) -> list[float]:
    """Hand yaws closing across a short side: the brick's yaw; a 2x2 also turned by 90°."""
    yaws = [float(brick.yaw)]
    if brick.size == "2x2":
        yaws.append(float(brick.yaw) + math.pi / 2.0)
    return yaws


def grasp_tip_z(brick: Brick, table_z: float, finger_clearance: float = FINGER_CLEARANCE) -> float:
    """Fingertip height: a little above the bottom of the brick's top layer."""
    return max(table_z, float(brick.top_z) - BRICK_HEIGHT) + finger_clearance


def footprint_of(brick: Brick) -> tuple[float, float]:
    """(length, width) of the brick's known footprint (its perceived size class)."""
    length, width, _ = BRICK_SIZES.get(brick.size, BRICK_SIZES["2x2"])
    return float(length), float(width)


class Obstacles:
    """The belief's cloud indexed for grasp checks: who owns each point, a 2-D tree."""

    def __init__(self, belief: TableBelief) -> None:
        cloud = np.asarray(belief.cloud, dtype=float).reshape(-1, 3)
        parts = [np.asarray(b.points, dtype=float).reshape(-1, 3) for b in belief.bricks]
        # The bricks' points are rows of the cloud; points of no brick (fragments)
        # belong to some object too and stay obstacles for every brick.
        if len(cloud) == 0 and parts:
            cloud = np.concatenate(parts)
        self.points = cloud
        self.owner = np.full(len(cloud), -1, dtype=np.int64)
        owned = np.concatenate(parts) if parts else np.zeros((0, 3))
        if len(cloud) and len(owned):
            # One query for all bricks (the same per point), owners set brick by brick.
            d, idx = cKDTree(cloud).query(owned, k=1)
            ends = np.cumsum([len(p) for p in parts])
            for brick, stop, pts in zip(belief.bricks, ends, parts, strict=True):
                at = slice(stop - len(pts), stop)
                self.owner[idx[at][d[at] < 1e-9]] = brick.id
        self.tree = cKDTree(cloud[:, :2]) if len(cloud) else None

    def around(self, brick: Brick, radius: float = NEAR_RADIUS) -> np.ndarray:
        """Points of other objects within ``radius`` (xy) of the brick's centre."""
        return self.around_each([brick], radius)[0]

    def around_each(self, bricks: Sequence[Brick], radius: float = NEAR_RADIUS,
                    ) -> list[np.ndarray]:
        """:meth:`around` of each brick (one tree query for all)."""
        if self.tree is None or not bricks:
            return [np.zeros((0, 3)) for _ in bricks]
        centres = np.array([np.asarray(b.centroid, float)[:2] for b in bricks])
        out = []
        for brick, found in zip(bricks, self.tree.query_ball_point(centres, radius), strict=True):
            idx = np.asarray(found, dtype=np.int64)
            out.append(self.points[idx[self.owner[idx] != brick.id]])
        return out


def brick_grasps(belief: TableBelief, brick: Brick, gripper: GripperGeometry, *,
                 openings: Iterable[float] = OPENINGS, obstacles: Obstacles | None = None,
                 finger_clearance: float = FINGER_CLEARANCE,
                 margin: float = MARGIN) -> list[GraspVerdict]:
    """Every candidate grasp of ``brick`` (each grasp yaw x each opening), checked."""
    obstacles = obstacles if obstacles is not None else Obstacles(belief)
    return _checked_grasps(belief, brick, obstacles.around(brick), gripper, tuple(openings),
                           finger_clearance, margin)


def _checked_grasps(belief: TableBelief, brick: Brick, near: np.ndarray,
                    gripper: GripperGeometry, openings: tuple[float, ...],
                    finger_clearance: float, margin: float) -> list[GraspVerdict]:
    """:func:`brick_grasps` among the points ``near`` the brick."""
    xy = top_face_center(brick)
    tip = grasp_tip_z(brick, float(belief.table_z), finger_clearance)
    merged = is_oversize(float(brick.extent[0]), float(brick.extent[1]))
    grasps = [Grasp(brick.id, at, yaw, tip, float(o), offset=offset)
              for yaw in grasp_yaws(brick) for offset, at in _grasp_centres(brick, xy, yaw, gripper)
              for o in openings]
    if merged:
        return [GraspVerdict(g, False, "merged bricks") for g in grasps]
    return check_grasps(near, grasps, gripper, footprint=footprint_of(brick),
                        top_z=float(brick.top_z), margin=margin)


def _grasp_centres(brick: Brick, xy: np.ndarray, yaw: float, gripper: GripperGeometry,
                   ) -> list[tuple[float, np.ndarray]]:
    """Where along a brick the pads may close: its top face's centre, and for a 2x4 the
    middle of each half too -- two 2x2 end to end look like one 2x4 from above, and a
    grasp on one half takes one brick either way (the pads, 21 mm wide, stay off the
    seam). An end counts only where the brick's own top face shows under the pads."""
    out = [(0.0, xy)]
    if brick.size != "2x4" or abs(yaw - float(brick.yaw)) > 1e-9:
        return out
    d = (BRICK_SIZES["2x4"][0] - BRICK_SIZES["2x2"][0]) / 2
    axis = np.array([math.cos(yaw), math.sin(yaw)])
    center = np.asarray(brick.centroid, float)[:2]
    pts = np.asarray(brick.points, float).reshape(-1, 3)
    top = pts[pts[:, 2] >= brick.top_z - TOP_FACE_DEPTH]
    along = (top[:, :2] - center) @ axis if len(top) else np.zeros(0)
    for sign in (1.0, -1.0):
        under = np.abs(along - sign * d) <= gripper.pad_width / 2
        if int(under.sum()) >= MIN_PAD_POINTS:
            out.append((sign * d, center + sign * d * axis))
    return out


def best_grasp(verdicts: Sequence[GraspVerdict]) -> Grasp | None:
    """The feasible grasp with the widest opening, then an end grasp of a 2x4 (one brick
    even when it is two 2x2), then the most clearance; None if none."""
    ok = [v.grasp for v in verdicts if v.feasible]
    if not ok:
        return None
    return max(ok, key=lambda g: (round(g.opening, 6), g.offset != 0.0, g.clearance))


def pickable_bricks(belief: TableBelief, gripper: GripperGeometry, *,
                    openings: Iterable[float] = OPENINGS,
                    finger_clearance: float = FINGER_CLEARANCE,
                    margin: float = MARGIN, only: Iterable[int] | None = None,
                    ) -> dict[int, Grasp]:
    """Brick id -> its best feasible grasp, for every pickable brick of the belief
    (of the bricks in ``only``, when given)."""
    obstacles = Obstacles(belief)
    openings = tuple(openings)
    wanted = None if only is None else set(only)
    bricks = [b for b in belief.bricks if wanted is None or b.id in wanted]
    out: dict[int, Grasp] = {}
    for brick, near in zip(bricks, obstacles.around_each(bricks), strict=True):
        g = best_grasp(_checked_grasps(belief, brick, near, gripper, openings,
                                       finger_clearance, margin))
        if g is not None:
            out[brick.id] = g
    return out
