"""Geometry the shelf planner and primitives decide with: lines of sight and footprints.

* :func:`segments_hit_boxes` — which boxes cut the segment from the camera to
  each point (the slab test, all points against all boxes at once). A point
  inside a box counts as hidden by it, so moving the box reveals it;
* :func:`occluder_masks` — per point, the bit set of the boxes hiding it:
  the per-voxel occluder masks that make simulating a move cheap (a voxel is
  revealed by removing a set of objects exactly when its mask is a subset);
* rectangles ``(x0, y0, x1, y1)`` in the support plane: :func:`rects_overlap`
  and :class:`FreeMap`, a summed-area table of the voxel columns that are free
  all the way up, for O(1) "is this footprint free" queries;
* the front hand's footprints reaching into the shelf to grasp
  (:func:`grasp_rects`) or push (:func:`push_rects`).

    >>> eye = np.zeros(3)
    >>> pts = np.array([[2.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    >>> segments_hit_boxes(eye, pts, np.array([[0.9, -0.1, -0.1]]), np.array([[1.1, 0.1, 0.1]]))[:, 0]
    array([ True, False])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bt_clutter.beliefs.shelf import FREE, ObjectBox, VoxelBelief
from bt_clutter.domain.shelf import (
    ANGLED_HANDS,
    SHELF,
    ArmBand,
    FrontHand,
    ShelfLayout,
    angled_width,
)

# Point-box pairs up to which the slab test runs on all pairs at once (no culling loop).
DIRECT_PAIRS = 200_000
# Rectangles of the hand start this far in front of the shelf (it enters from outside).
OUTSIDE = 0.10
# The angled hands' lines into the shelf are named by their lateral offset at this depth
# (m: an outer column's second row), in :class:`FrontReach` (``angled_ys``).
ANGLED_LINE_X = 0.73
_ANGLED_SLOPES = {h.approach: math.tan(math.radians(h.heading_deg)) for h in ANGLED_HANDS}


def segments_hit_boxes(eye: np.ndarray, points: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                       chunk: int = 32) -> np.ndarray:
    """(n_points, n_boxes) bool: whether the segment ``eye -> point`` meets box ``lo..hi``.

    The slab test, vectorised; points whose direction from the eye lies outside a
    box's angular extent (the bounds of its projected corners, on the plane
    facing the points' mean direction) are skipped for that box.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    lo = np.asarray(lo, dtype=np.float64).reshape(-1, 3)
    hi = np.asarray(hi, dtype=np.float64).reshape(-1, 3)
    out = np.zeros((len(points), len(lo)), dtype=bool)
    if len(points) == 0 or len(lo) == 0:
        return out
    d = points - eye
    if len(points) * len(lo) <= DIRECT_PAIRS:  # few pairs: all at once beats a loop over boxes
        dd = np.where(np.abs(d) < 1e-12, 1e-12, d)
        inv = (1.0 / dd)[:, None, :]
        a = (lo[None] - eye) * inv
        e = (hi[None] - eye) * inv
        t_near = np.minimum(a, e).max(axis=2)
        t_far = np.maximum(a, e).min(axis=2)
        result: np.ndarray = (t_far >= np.maximum(t_near, 0.0)) & (t_near <= 1.0)
        return result
    forward = d.mean(axis=0)
    forward /= max(float(np.linalg.norm(forward)), 1e-12)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-6:
        right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    depth = d @ forward
    usable = depth > 1e-9
    uv = np.stack([d @ right, d @ up], axis=1) / np.where(usable, depth, 1.0)[:, None]
    corners = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), -1).reshape(-1, 3)
    d = np.where(np.abs(d) < 1e-12, 1e-12, d)
    inv = 1.0 / d
    for b in range(len(lo)):
        c = np.where(corners, hi[b], lo[b]) - eye
        cd = c @ forward
        if np.all(cd > 1e-9):
            cuv = np.stack([c @ right, c @ up], axis=1) / cd[:, None]
            umin, vmin = cuv.min(axis=0)
            umax, vmax = cuv.max(axis=0)
            sel = np.flatnonzero(usable & (uv[:, 0] >= umin) & (uv[:, 0] <= umax)
                                 & (uv[:, 1] >= vmin) & (uv[:, 1] <= vmax))
        else:
            sel = np.arange(len(points))
        if len(sel) == 0:
            continue
        a = (lo[b] - eye) * inv[sel]
        e = (hi[b] - eye) * inv[sel]
        t_near = np.minimum(a, e).max(axis=1)
        t_far = np.maximum(a, e).min(axis=1)
        out[sel, b] = (t_far >= np.maximum(t_near, 0.0)) & (t_near <= 1.0)
    return out


def occluder_masks(eye: np.ndarray, points: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray) -> np.ndarray:
    """(n_points,) int64: bit ``i`` set when box ``i`` hides the point (at most 62 boxes)."""
    if len(lo) > 62:
        raise ValueError(f"at most 62 occluding boxes, got {len(lo)}")
    hits = segments_hit_boxes(eye, points, lo, hi)
    weights = (np.int64(1) << np.arange(hits.shape[1], dtype=np.int64))
    return (hits.astype(np.int64) * weights).sum(axis=1) if hits.shape[1] else np.zeros(
        len(points), dtype=np.int64)


def rects_overlap(a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(len(a), len(b)) bool: rectangles ``(x0, y0, x1, y1)`` closer than ``margin``."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    return ((a[:, None, 0] < b[None, :, 2] + margin) & (b[None, :, 0] < a[:, None, 2] + margin)
            & (a[:, None, 1] < b[None, :, 3] + margin) & (b[None, :, 1] < a[:, None, 3] + margin))


def box_rects(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Footprints ``(x0, y0, x1, y1)`` of boxes ``lo..hi`` (n, 3)."""
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    return np.stack([lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]], axis=1)


class FreeMap:
    """Which footprints stand on voxel columns that are free from ``first_layer`` up.

    The layer touching the support is never seen free (its bottom lies on the
    support), so columns start one layer up by default; every object stands on
    the support and fills the layers above it, so a free column holds none.
    """

    def __init__(self, voxels: VoxelBelief, first_layer: int = 1) -> None:
        grid = voxels.grid
        free = (voxels.state.reshape(grid.shape) == FREE)[:, :, first_layer:]
        column_free = free.all(axis=2) if free.shape[2] else np.ones(grid.shape[:2], bool)
        blocked = (~column_free).astype(np.int32)
        self.sat = np.zeros((grid.shape[0] + 1, grid.shape[1] + 1), dtype=np.int32)
        self.sat[1:, 1:] = blocked.cumsum(0).cumsum(1)
        self.lo = grid.lo[:2]
        self.size = grid.size
        self.shape = np.asarray(grid.shape[:2])
        self.column_free = column_free

    def free(self, rects: np.ndarray) -> np.ndarray:
        """(n,) bool: every column any part of rectangle ``(x0, y0, x1, y1)`` covers is free
        (rectangles reaching outside the grid are not free)."""
        r = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
        i0 = np.floor((r[:, 0] - self.lo[0]) / self.size + 1e-9).astype(np.int64)
        j0 = np.floor((r[:, 1] - self.lo[1]) / self.size + 1e-9).astype(np.int64)
        i1 = np.ceil((r[:, 2] - self.lo[0]) / self.size - 1e-9).astype(np.int64)
        j1 = np.ceil((r[:, 3] - self.lo[1]) / self.size - 1e-9).astype(np.int64)
        inside = (i0 >= 0) & (j0 >= 0) & (i1 <= self.shape[0]) & (j1 <= self.shape[1]) & (
            i1 > i0) & (j1 > j0)
        i0, i1 = np.clip(i0, 0, self.shape[0]), np.clip(i1, 0, self.shape[0])
        j0, j1 = np.clip(j0, 0, self.shape[1]), np.clip(j1, 0, self.shape[1])
        s = self.sat
        blocked = s[i1, j1] - s[i0, j1] - s[i1, j0] + s[i0, j0]
        result: np.ndarray = inside & (blocked == 0)
        return result


# --------------------------------------------------------------------------- the hand's footprints


def wall_rects(layout: ShelfLayout) -> np.ndarray:
    """Footprints of the shelf's side walls and back wall (the hand must keep out of them)."""
    lo_y, hi_y = layout.center_y - layout.half_width, layout.center_y + layout.half_width
    b = layout.board
    return np.array([
        (layout.front_x, lo_y - b, layout.back_x + b, lo_y),
        (layout.front_x, hi_y, layout.back_x + b, hi_y + b),
        (layout.back_x, lo_y - b, layout.back_x + b, hi_y + b),
    ])


def _rects(*rects: tuple[float, float, float, float]) -> np.ndarray:
    """The non-empty rectangles among ``rects``."""
    r = np.array(rects, dtype=np.float64).reshape(-1, 4)
    return r[(r[:, 2] > r[:, 0]) & (r[:, 3] > r[:, 1])]


def grasp_rects(hand: FrontHand, front_x: float, x_grasp: float, y: float,
                width: float, inside: tuple[float, float, float] | None = None) -> np.ndarray:
    """Footprints of the hand, opened around an object ``width`` wide (across its
    fingers), reaching from the front to a grasp at ``(x_grasp, y)``. An angled hand's
    (its ``heading_deg``) sweep a slanted strip: cut in :data:`ANGLED_SLICE` bands of x,
    each band's y extent, and within ``inside`` (the interior's y bounds and its back x:
    its walls are the reach model's, the robot's IK among the boards)."""
    x0 = front_x - OUTSIDE
    span = hand.finger_half_span(width)
    arm = arm_rects(hand, front_x, x_grasp, y, inside)
    if hand.heading_deg:
        parts = ((span, hand.finger_reach), (hand.palm_half_width, -hand.palm_behind),
                 (hand.wrist_half_width, -hand.wrist_behind))
        return np.vstack([*(_slanted(x0, x_grasp, y, math.radians(hand.heading_deg), half,
                                     ahead, inside) for half, ahead in parts), arm])
    return np.vstack([_rects(
        (x0, y - span, x_grasp + hand.finger_reach, y + span),
        (x0, y - hand.palm_half_width, x_grasp - hand.palm_behind, y + hand.palm_half_width),
        (x0, y - hand.wrist_half_width, x_grasp - hand.wrist_behind, y + hand.wrist_half_width),
    ), arm])


def arm_rects(hand: FrontHand, front_x: float, x_grasp: float, y: float,
              inside: tuple[float, float, float] | None = None) -> np.ndarray:
    """The footprint (0 or 1, 4) of the arm behind ``hand`` among the objects when the hand
    reaches a grasp at ``(x_grasp, y)`` (its :class:`~bt_clutter.domain.shelf.ArmBand`)."""
    band = arm_bands(hand.arm, front_x, np.array([x_grasp]), np.array([y]), np.array([y]),
                     inside)
    return _rects(*map(tuple, band))


def arm_rects_many(hand: FrontHand, front_x: float, x_grasp: np.ndarray, y: np.ndarray,
                   inside: tuple[float, float, float] | None = None) -> np.ndarray:
    """:func:`arm_rects` of many grasps at once: (n, 4), an empty rectangle (x1 <= x0)
    where the arm stays in front of the shelf."""
    y = np.asarray(y, dtype=float)
    return arm_bands(hand.arm, front_x, np.asarray(x_grasp, dtype=float), y, y, inside)


def arm_bands(arm: ArmBand | None, front_x: float, x_hand: np.ndarray, y_lo: np.ndarray,
              y_hi: np.ndarray, inside: tuple[float, float, float] | None = None) -> np.ndarray:
    """(n, 4) footprints of ``arm`` while its hand (grasp target at ``x_hand``) spans
    ``y_lo..y_hi`` (a grasp: one y; a push: its whole way): from the shelf's front face,
    its -Y extent taken at ``y_lo``, its +Y one at ``y_hi``, within the interior's y bounds
    (``inside``, else the shipped shelf's): the reach model's IK already keeps the arm off
    the boards, so a band never counts as meeting a wall. An empty rectangle (x1 <= x0)
    where the arm stays in front of the shelf, or there is no arm."""
    lo_y, hi_y = (inside[0], inside[1]) if inside is not None else (
        SHELF.center_y - SHELF.half_width, SHELF.center_y + SHELF.half_width)
    x0 = np.full(len(y_lo), front_x)
    if arm is None:
        return np.stack([x0, y_lo, x0, y_hi], axis=1)
    right, _ = arm.extents(y_lo)
    _, left = arm.extents(y_hi)
    return np.stack([x0, np.maximum(y_lo - right, lo_y), np.maximum(x_hand - arm.behind, x0),
                     np.minimum(y_hi + left, hi_y)], axis=1)


ANGLED_SLICE = 0.01  # m: the bands of x an angled hand's footprints are cut in


def _slanted(x0: float, xg: float, yg: float, heading: float, half: float, ahead: float,
             inside: tuple[float, float, float] | None) -> np.ndarray:
    """Bands of the strip ``half`` wide either side of the line through ``(xg, yg)`` at
    ``heading``, from ``x0`` to ``ahead`` along it past the grasp target."""
    c, s = math.cos(heading), math.sin(heading)
    back = (x0 - xg) / c - half * abs(s) / c  # far enough back to cover x0
    corners = np.array([[xg + t * c - k * half * s, yg + t * s + k * half * c]
                        for t in (back, ahead) for k in (-1.0, 1.0)])
    x_hi = float(corners[:, 0].max()) if inside is None else min(float(corners[:, 0].max()),
                                                                  inside[2])
    out = []
    for xa in np.arange(x0, x_hi, ANGLED_SLICE):
        xb = min(xa + ANGLED_SLICE, x_hi)
        ys = _band_ys(corners[[0, 1, 3, 2]], float(xa), float(xb))
        if ys is None:
            continue
        lo, hi = ys
        if inside is not None:
            lo, hi = max(lo, inside[0]), min(hi, inside[1])
        out.append((float(xa), lo, float(xb), hi))
    return _rects(*out)


def _band_ys(poly: np.ndarray, xa: float, xb: float) -> tuple[float, float] | None:
    """The y extent of the convex polygon ``poly`` (corners in order) within xa <= x <= xb."""
    pts = []
    n = len(poly)
    for k in range(n):
        (ax, ay), (bx, by) = poly[k], poly[(k + 1) % n]
        if xa <= ax <= xb:
            pts.append(ay)
        for edge in (xa, xb):
            if (ax - edge) * (bx - edge) < 0:
                pts.append(ay + (by - ay) * (edge - ax) / (bx - ax))
    return (min(pts), max(pts)) if pts else None


def across_width(hand: FrontHand, lo: np.ndarray, hi: np.ndarray,
                 cap: float | None = None) -> float:
    """The box ``lo..hi``'s extent across the hand's fingers (turned, for an angled hand),
    at most ``cap`` (an object of known size: its footprint's diagonal)."""
    depth, width = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    if not hand.heading_deg:
        return width
    across = angled_width(depth, width, hand.heading_deg)
    return across if cap is None else min(across, cap)


def push_rects(hand: FrontHand, front_x: float, x_tip: float, y0: float, y1: float) -> np.ndarray:
    """Footprints of the turned hand entering beside an object at ``y0`` and pushing to
    ``y1``: its closed fingers (thin), the housing behind them and the wrist."""
    x_start = front_x - OUTSIDE
    lo_y, hi_y = min(y0, y1), max(y0, y1)
    fingers = hand.pusher_finger_half_width
    return np.vstack([_rects(
        (x_tip - hand.pusher_housing_behind, lo_y - fingers, x_tip + hand.pusher_reach,
         hi_y + fingers),
        (x_start, lo_y - hand.pusher_half_width, x_tip + hand.pusher_housing_reach,
         hi_y + hand.pusher_half_width),
        (x_start, lo_y - hand.pusher_wrist_half_width, x_tip - hand.pusher_wrist_behind,
         hi_y + hand.pusher_wrist_half_width),
    ), _rects(*map(tuple, pusher_arm_rects(hand, front_x, x_tip, np.array([y0]),
                                           np.array([y1]))))])


def pusher_arm_rects(hand: FrontHand, front_x: float, x_tip: float, y0: np.ndarray,
                     y1: np.ndarray) -> np.ndarray:
    """(n, 4) footprints of the arm behind the turned hand pushing from ``y0`` to ``y1``
    (its ``pusher_arm``: :func:`arm_bands` either side of the whole push)."""
    y0, y1 = np.asarray(y0, dtype=float), np.asarray(y1, dtype=float)
    return arm_bands(hand.pusher_arm, front_x, np.full(len(y0), x_tip), np.minimum(y0, y1),
                     np.maximum(y0, y1))


@dataclass(frozen=True)
class PushPose:
    """A sideways push: the turned hand enters beside the object at ``y_start`` (grasp
    target at ``x_tip``: its closed fingers beside the object's front, its housing in
    front of the object) and slides to ``y_end``; the object moves by ``dy``."""

    x_tip: float
    y_start: float
    y_end: float
    dy: float


def push_depth_for(hand: FrontHand, top_above_tip: float) -> float:
    """How far behind the front face of an object whose top stands ``top_above_tip`` above
    the pushing hand's grasp target that target may go: the turned hand's housing leans
    forward (its pitch), and must stay ``push_margin`` in front of the face up to the
    object's top (at most ``push_depth``, at least 0: the fingertips still reach past)."""
    h = float(np.clip(top_above_tip, 0.0, hand.pusher_housing_top))
    room = hand.pusher_housing_behind - hand.pusher_lean * h - hand.push_margin
    return float(np.clip(room, 0.0, hand.push_depth))


def push_pose(lo: np.ndarray, hi: np.ndarray, dy: float, hand: FrontHand,
              gap: float = 0.005, support_z: float | None = None) -> PushPose:
    """The push moving the box ``lo..hi`` by ``dy`` along Y (the grasp target at most
    ``hand.push_depth`` past its front face, at most to mid-depth, and, given the support's
    height, no deeper than keeps the leaning housing in front of it: the hand stays as
    shallow as it can)."""
    depth = min(hand.push_depth, float(hi[0] - lo[0]) / 2.0)
    if support_z is not None:
        depth = min(depth, push_depth_for(hand, float(hi[2]) - support_z - hand.push_height))
    x_tip = float(lo[0]) + depth
    y = (float(lo[1]) - hand.pusher_finger_half_width - gap if dy > 0
         else float(hi[1]) + hand.pusher_finger_half_width + gap)
    return PushPose(x_tip, y, y + dy, dy)


# Beside a foreground edge a structured-light camera loses up to this much (its projector's
# shadow, edge dropout): with depth noise a cereal box had 3 cm of unseen columns beside it
# on a shelf otherwise seen free, and no push was ever planned (3 objects, scene 2).
EDGE_DROPOUT = 0.015


def push_front(strip: np.ndarray, obj: ObjectBox, sign: np.ndarray | float,
               cell: float) -> np.ndarray:
    """The part of a push's swept strip (n, 4) that must be seen free: beside the object's
    front third, two voxel columns and ``EDGE_DROPOUT`` away from it. Further back its own
    shadow (the camera looks from the front) and the carving's margin at depth edges leave
    the space beside it unseen; that part only has to hold no known object."""
    out = np.array(strip, dtype=float).reshape(-1, 4).copy()
    out[:, 2] = obj.lo[0] + (obj.hi[0] - obj.lo[0]) / 3.0
    sign = np.broadcast_to(np.asarray(sign, dtype=float), (len(out),))
    gap = 2 * cell + EDGE_DROPOUT
    out[:, 1] = np.where(sign > 0, np.minimum(out[:, 1] + gap, out[:, 3] - cell), out[:, 1])
    out[:, 3] = np.where(sign > 0, out[:, 3], np.maximum(out[:, 3] - gap, out[:, 1] + cell))
    return out


def grasp_x(box: ObjectBox | tuple[np.ndarray, np.ndarray], hand: FrontHand) -> float:
    """Where the grasp target goes: ``grasp_depth`` behind the front face (at most mid-depth)."""
    lo, hi = (box.lo, box.hi) if isinstance(box, ObjectBox) else box
    return float(lo[0] + min(hand.grasp_depth, (hi[0] - lo[0]) / 2.0))


@dataclass(frozen=True)
class FrontReach:
    """How deep into the shelf the robot's front hand reaches, by lateral offset: the
    robot's own reach model (its IK among the shelf's boards, known a priori), never the
    scene. ``grasp_x[i]`` / ``push_x[i]``: the deepest grasp target x of a level front
    grasp / edge-on push at ``ys[i]`` (NaN: none), along the straight line in from the
    front; ``pitched_grasp_x`` / ``pitched_push_x`` the same for the pitched hand
    (:data:`~bt_clutter.domain.shelf.PITCHED_HAND`). ``tray_reached[h, slot, k]``: whether
    hand ``h`` (0 level, 1 pitched) reaches every pose of a place on and a pick from tray
    slot ``slot`` (waiting in front, the grasp, lifted, the retreat) of an object up to
    ``tray_depths[k]`` deep (:meth:`reaches_tray`; empty: not modelled, reached).
    ``angled_grasp_x[i]``: the deepest grasp x of an angled hand
    (:data:`~bt_clutter.domain.shelf.ANGLED_HANDS`) along its line whose lateral offset
    at :data:`ANGLED_LINE_X` is ``angled_ys[i]`` (the left hand's where that is > 0, the
    right one's where < 0; NaN: none; empty: no angled hand); its tray leg is the
    pitched hand's.

    A query between two sampled offsets takes the shallower of the two (the sampling is
    coarse and reach falls off towards the walls); offsets outside ``ys`` are not reached.

        >>> ys = np.array([-0.1, 0.0, 0.1])
        >>> reach = FrontReach(ys, np.array([0.6, 0.7, 0.5]), np.full(3, 0.6),
        ...                    np.full(3, 0.75), np.full(3, 0.75))
        >>> reach.reachable("grasp", np.array([0.65, 0.65, 0.55]), np.array([-0.05, 0.0, 0.2]))
        array([False,  True, False])
        >>> reach.reachable("grasp", np.array([0.65, 0.65]), np.array([-0.05, 0.0]),
        ...                 approach="front_pitched")
        array([ True,  True])
    """

    ys: np.ndarray
    grasp_x: np.ndarray
    push_x: np.ndarray
    pitched_grasp_x: np.ndarray
    pitched_push_x: np.ndarray
    tray_depths: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tray_reached: np.ndarray = field(default_factory=lambda: np.zeros((2, 0, 0), dtype=bool))
    angled_ys: np.ndarray = field(default_factory=lambda: np.zeros(0))
    angled_grasp_x: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def reaches_tray(self, slot: int, depth: float, approach: str = "front") -> bool:
        """Whether the hand reaches every pose of a pick from or place on tray ``slot`` of
        an object ``depth`` deep (the next deeper sampled depth decides; deeper than all
        sampled: not reached). Not modelled: reached."""
        depths = np.asarray(self.tray_depths, dtype=float)
        table = np.asarray(self.tray_reached, dtype=bool)
        if len(depths) == 0 or table.size == 0:
            return True
        k = int(np.searchsorted(depths, depth - 1e-9))
        if k >= len(depths) or not 0 <= slot < table.shape[1]:
            return False
        return bool(table[int(approach != "front"), slot, k])  # angled: the pitched leg

    def deepest(self, kind: str, y: np.ndarray, approach: str = "front") -> np.ndarray:
        """(n,) the deepest x reached at lateral offsets ``y`` (``-inf`` outside); for an
        angled hand, ``y`` are its lines' offsets at :data:`ANGLED_LINE_X`."""
        pitched = approach == "front_pitched"
        y = np.atleast_1d(np.asarray(y, dtype=float))
        if approach in _ANGLED_SLOPES:
            if kind not in ("grasp", "pick") or len(self.angled_ys) == 0:
                return np.full(len(y), -np.inf)
            side = np.sign(_ANGLED_SLOPES[approach])
            ys, table = np.asarray(self.angled_ys), np.asarray(self.angled_grasp_x)
            table = np.where(np.isfinite(table) & (np.sign(ys) == side), table, -np.inf)
            return self._lookup(ys, table, y)
        if kind in ("grasp", "pick"):
            table = self.pitched_grasp_x if pitched else self.grasp_x
        elif kind == "push":
            table = self.pitched_push_x if pitched else self.push_x
        else:
            raise ValueError(f"kind must be grasp, pick or push, got {kind!r}")
        return self._lookup(self.ys, np.where(np.isfinite(table), table, -np.inf), y)

    @staticmethod
    def _lookup(ys: np.ndarray, table: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The table at ``y``: between two samples the shallower, outside ``-inf``."""
        i = np.clip(np.searchsorted(ys, y, side="right") - 1, 0, len(ys) - 1)
        j = np.clip(i + 1, 0, len(ys) - 1)
        on_node = np.isclose(y, ys[i])
        out = np.where(on_node, table[i], np.minimum(table[i], table[j]))
        inside = (y >= ys[0] - 1e-9) & (y <= ys[-1] + 1e-9)
        return np.where(inside, out, -np.inf)

    def reachable(self, kind: str, x: np.ndarray | float, y: np.ndarray | float,
                  approach: str = "front") -> np.ndarray:
        """(n,) bool: a ``kind`` (``grasp``/``pick`` or ``push``) hand pose at ``(x, y)``
        with the level (``front``) or pitched (``front_pitched``) hand."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        y = np.asarray(y, dtype=float)
        if approach in _ANGLED_SLOPES:  # the line through (x, y), named at ANGLED_LINE_X
            y = y - _ANGLED_SLOPES[approach] * (x - ANGLED_LINE_X)
        result: np.ndarray = x <= self.deepest(kind, y, approach) + 1e-9
        return result

    def rows_grasped(self, row_fronts: np.ndarray | list[float], hand: FrontHand,
                     approach: str = "front") -> int:
        """How many rows, front first, whose objects ``hand`` grasps somewhere along the
        shelf: its grasp target (``grasp_depth`` behind an object standing at the row's
        front) within the deepest grasp of the table. The contextual search's cells ask
        this of the level hand: deeper rows are the pitched hand's."""
        deepest = self.pitched_grasp_x if approach == "front_pitched" else self.grasp_x
        finite = np.asarray(deepest, dtype=float)
        finite = finite[np.isfinite(finite)]
        if len(finite) == 0:
            return 0
        reached = np.asarray(row_fronts, dtype=float) + hand.grasp_depth <= finite.max() + 1e-9
        return int(np.argmin(reached)) if not reached.all() else len(reached)
