"""A cheap quasi-static 2-D push model of bricks on a table, for choosing perturbations.

Spread and tumble (thesis 2.5.2) move bricks by pushing them; which push
helps most depends on what it drives where. This model predicts that on the
belief, in the table plane, well enough to rank a handful of candidate pushes
in milliseconds:

* a brick is a :class:`Body`: an oriented rectangle (its footprint) with a
  vertical extent ``[bottom, top]`` and the cloud points perception saw on it;
* a :class:`Push` moves the closed fingers (a small rectangle, bottom at the
  fingertips) along a straight segment; a spread that presses on a brick's
  top drags that brick along rigidly (``carry``);
* quasi-static, translation only: every step (``step`` metres), whatever the
  pusher or a moving brick overlaps at overlapping heights moves with it, by
  the same step, and so on down the chain; bricks resting on a moving brick
  ride along; a brick whose support has moved away falls to what is under its
  centre (the table or a brick). Friction is taken as high (pushed bricks
  move with the pusher and stop when it stops); rotation is not modelled;
* :func:`simulate` returns the bodies after the pushes, points moved rigidly
  with them, so the caller can ask perception's grasp test which bricks would
  be pickable then (:func:`evaluate` takes that test as a function: planners
  do not import perception).

    >>> a = Body(0, np.array([0.50, 0.0]), 0.0, np.array([0.0159, 0.0159]), 0.0, 0.0192)
    >>> b = Body(1, np.array([0.5325, 0.0]), 0.0, np.array([0.0159, 0.0159]), 0.0, 0.0192)
    >>> after = simulate([a, b], [Push(np.array([0.50, 0.0]), np.array([0.55, 0.0]),
    ...                               z=0.017, carry=0)])
    >>> [round(float(x.xy[0]), 3) for x in after]
    [0.55, 0.582]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

# Two height intervals touch when they overlap by more than this (m).
HEIGHT_OVERLAP = 0.002
# A brick rests on another when its bottom is within this of the other's top (m).
REST_TOLERANCE = 0.004
# A brick falls when less than this fraction of its footprint rests on something.
MIN_SUPPORT = 0.4
# Footprints closer than this count as touching (m): rendered neighbours at rest
# are often a fraction of a millimetre apart.
CONTACT_GAP = 0.0005


@dataclass(frozen=True)
class Body:
    """One brick: footprint, vertical extent and the points seen on it (world frame)."""

    id: int
    xy: np.ndarray  # (2,) footprint centre
    yaw: float  # direction of the footprint's first half extent
    half: np.ndarray  # (2,) half length, half width
    bottom: float  # z of its underside
    top: float  # z of its top face
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def moved(self, dxy: np.ndarray, dz: float = 0.0) -> Body:
        """This body translated by ``dxy`` (and ``dz``), points with it."""
        pts = self.points
        if len(pts):
            pts = pts + np.array([dxy[0], dxy[1], dz])
        return replace(self, xy=self.xy + dxy, bottom=self.bottom + dz, top=self.top + dz,
                       points=pts)


@dataclass(frozen=True)
class Push:
    """The closed fingers moving in a straight line from ``start`` to ``end`` (xy).

    ``z`` is the fingertips' height: bodies whose top is not above it pass
    under. ``half`` is the fingers' footprint, (along the motion, across it);
    the default is the Panda's closed fingers (21 mm pads, two 14.3 mm fingers).
    ``carry``: id of a body the fingers press on and drag (spread on top).
    """

    start: np.ndarray
    end: np.ndarray
    z: float
    half: tuple[float, float] = (0.0105, 0.0143)
    carry: int | None = None


def rect_gaps(ca: ArrayLike, ya: ArrayLike, ha: ArrayLike,
              cb: ArrayLike, yb: ArrayLike, hb: ArrayLike) -> np.ndarray:
    """Separating-axis gap between oriented rectangles (negative: they overlap).

    ``c*`` centres (..., 2), ``y*`` yaws (...), ``h*`` half extents (..., 2),
    broadcast together. The largest separation along the four edge normals: a
    lower bound of the distance, exact when the closest features are parallel.
    """
    normals, ra, rb = _pair_axes(ya, ha, yb, hb)
    return _gaps_from(ca, cb, normals, ra, rb)


def _pair_axes(ya: ArrayLike, ha: ArrayLike, yb: ArrayLike, hb: ArrayLike,
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The four edge normals of rectangle pairs (..., 4, 2) and each rectangle's half
    extents projected on them (..., 4): what a pair's gap needs besides its centres."""
    def axes(y: np.ndarray) -> np.ndarray:
        c, s = np.cos(y), np.sin(y)
        return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)  # (..., 2, 2)

    ua, ub = axes(np.asarray(ya, float)), axes(np.asarray(yb, float))
    ua, ub = np.broadcast_arrays(ua, ub)
    normals = np.concatenate([ua, ub], axis=-2)  # (..., 4, 2)
    ra = np.sum(np.asarray(ha, float)[..., None, :]
                * np.abs(np.einsum("...kj,...ij->...ki", normals, ua)), -1)
    rb = np.sum(np.asarray(hb, float)[..., None, :]
                * np.abs(np.einsum("...kj,...ij->...ki", normals, ub)), -1)
    return normals, ra, rb


def _gaps_from(ca: ArrayLike, cb: ArrayLike, normals: np.ndarray, ra: np.ndarray,
               rb: np.ndarray) -> np.ndarray:
    d = (np.asarray(cb, float) - np.asarray(ca, float))[..., None, :]
    dist = np.abs(np.sum(d * normals, -1))
    result: np.ndarray = np.max(dist - ra - rb, axis=-1)
    return result


def _inside(points_xy: np.ndarray, xy: np.ndarray, yaw: float, half: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    rel = points_xy - xy
    u = rel[:, 0] * c + rel[:, 1] * s
    v = -rel[:, 0] * s + rel[:, 1] * c
    result: np.ndarray = (np.abs(u) <= half[0] + 1e-9) & (np.abs(v) <= half[1] + 1e-9)
    return result


def _samples(body: Body, n: int = 5) -> np.ndarray:
    """An n x n grid of points inside the body's footprint (xy)."""
    return _grid(body.xy, body.yaw, body.half, n)


def support_fraction(body: Body, others: Sequence[Body], table_z: float = 0.0) -> float:
    """Share of the body's footprint resting on the table or on bodies just below it."""
    if body.bottom <= table_z + REST_TOLERANCE:
        return 1.0
    pts = _samples(body)
    held = np.zeros(len(pts), dtype=bool)
    for o in others:
        if o.id != body.id and abs(o.top - body.bottom) <= REST_TOLERANCE:
            held |= _inside(pts, o.xy, o.yaw, o.half)
    return float(held.mean())


class _Scene:
    """Mutable arrays of the bodies during a simulation."""

    def __init__(self, bodies: Sequence[Body], table_z: float) -> None:
        self.bodies = list(bodies)
        self.table_z = table_z
        self.xy = np.array([b.xy for b in bodies], dtype=float).reshape(-1, 2)
        self.yaw = np.array([b.yaw for b in bodies], dtype=float)
        self.half = np.array([b.half for b in bodies], dtype=float).reshape(-1, 2)
        self.bottom = np.array([b.bottom for b in bodies], dtype=float)
        self.top = np.array([b.top for b in bodies], dtype=float)
        self.dz = np.zeros(len(bodies))
        self.index = {b.id: i for i, b in enumerate(bodies)}
        # Bodies translate but never turn here, so the separating axes of every pair and
        # the half extents projected on them are fixed: computed once (as rect_gaps
        # does), each step is then one projection of the centres' offsets.
        self._pair_normals, self._pair_ra, self._pair_rb = _pair_axes(
            self.yaw[:, None], self.half[:, None], self.yaw[None], self.half[None])
        # For the same reason each body's footprint frame and its support samples'
        # offsets (the terms of _inside and _grid) are fixed.
        self.cos = np.array([math.cos(y) for y in self.yaw])
        self.sin = np.array([math.sin(y) for y in self.yaw])
        # The support test has always turned its samples with numpy's cos, _inside with
        # math's: each keeps its own (they agree to the bit here, but nothing promises it).
        self._support_cos, self._support_sin = np.cos(self.yaw), np.sin(self.yaw)
        self._grid_terms = _grid_terms(self.cos, self.sin, self.half)

    def gaps(self, bodies: np.ndarray, xy: np.ndarray, others: np.ndarray) -> np.ndarray:
        """(bodies, others): ``rect_gaps`` of each of ``bodies``, its centre at the row of
        ``xy``, against each of ``others``."""
        pair = bodies[:, None], others[None]
        return _gaps_from(xy[:, None], self.xy[others][None], self._pair_normals[pair],
                          self._pair_ra[pair], self._pair_rb[pair])

    def pushed(self, movers: np.ndarray, free: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """(movers, free): which ``free`` bodies each of ``movers`` drives along when it
        moves by ``delta``: those it would overlap then (footprints and heights), and
        those resting on it."""
        gaps = self.gaps(movers, self.xy[movers] + delta, free)
        lo = np.maximum(self.bottom[movers][:, None], self.bottom[free][None])
        hi = np.minimum(self.top[movers][:, None], self.top[free][None])
        overlap = (gaps < -CONTACT_GAP) & (hi - lo > HEIGHT_OVERLAP)
        on = np.abs(self.bottom[free][None] - self.top[movers][:, None]) <= REST_TOLERANCE
        result: np.ndarray = overlap | (on & self.over(free, movers))
        return result

    def over(self, at: np.ndarray, bodies: np.ndarray) -> np.ndarray:
        """(bodies, at): whether the centre of each of ``at`` lies over each footprint of
        ``bodies`` (:func:`_inside`, many at once)."""
        rel = self.xy[at][None] - self.xy[bodies][:, None]
        c, s = self.cos[bodies][:, None], self.sin[bodies][:, None]
        u = rel[..., 0] * c + rel[..., 1] * s
        v = -rel[..., 0] * s + rel[..., 1] * c
        half = self.half[bodies]
        result: np.ndarray = ((np.abs(u) <= (half[:, 0] + 1e-9)[:, None])
                              & (np.abs(v) <= (half[:, 1] + 1e-9)[:, None]))
        return result

    def rests_on(self, moving: np.ndarray) -> np.ndarray:
        """Which bodies have their bottom at the top of a body in the mask ``moving``."""
        result: np.ndarray = np.any(np.abs(self.bottom[:, None] - self.top[moving][None]) <= REST_TOLERANCE,
                                    axis=1)
        return result

    def body(self, i: int) -> Body:
        b = self.bodies[i]
        return b.moved(self.xy[i] - b.xy, float(self.dz[i]))

    def support(self, i: int) -> float:
        """Share of body ``i``'s footprint resting on bodies whose top is at its bottom."""
        return float(self.supports(np.array([i]))[0])

    def supports(self, bodies: np.ndarray) -> np.ndarray:
        """:meth:`support` of each of ``bodies``, at once: each one's :func:`_grid` samples
        over every body whose top is at its bottom."""
        below = np.abs(self.top[None] - self.bottom[bodies][:, None]) <= REST_TOLERANCE
        below[np.arange(len(bodies)), bodies] = False  # (bodies, all)
        cu, sv, su, cv = self._grid_terms[:, bodies]
        x, y = self.xy[bodies, 0][:, None], self.xy[bodies, 1][:, None]
        rx = (x + cu - sv)[..., None] - self.xy[:, 0]  # (bodies, samples, all)
        ry = (y + su + cv)[..., None] - self.xy[:, 1]
        c, s = self._support_cos, self._support_sin
        u = rx * c + ry * s
        v = -rx * s + ry * c
        held = ((np.abs(u) <= self.half[:, 0] + 1e-9) & (np.abs(v) <= self.half[:, 1] + 1e-9)
                & below[:, None, :])
        result: np.ndarray = np.count_nonzero(held.any(axis=2), axis=1) / cu.shape[1]
        return result

    def settle(self, candidates: np.ndarray) -> None:
        """Unsupported bodies among ``candidates`` fall (lowest first) onto what lies under
        their centre: the table or a body."""
        piled = candidates[self.bottom[candidates] > self.table_z + REST_TOLERANCE]
        order = piled[np.argsort(self.bottom[piled])]
        while len(order):
            # Supports change only when a body falls: those before the first to fall
            # stand, those after it are checked again.
            weak = np.flatnonzero(self.supports(order) < MIN_SUPPORT)
            if len(weak) == 0:
                return
            self.fall(int(order[weak[0]]))
            order = order[weak[0] + 1:]

    def fall(self, i: int) -> None:
        """Body ``i`` drops onto what lies under its centre: the table or a body."""
        lower = np.flatnonzero(self.top <= self.bottom[i] + REST_TOLERANCE)
        lower = lower[lower != i]
        under = lower[self.over(np.array([i]), lower)[:, 0]]
        floor = max([self.table_z, *[float(self.top[j]) for j in under]])
        drop = float(self.bottom[i] - floor)
        self.bottom[i] -= drop
        self.top[i] -= drop
        self.dz[i] -= drop


def _grid_terms(cos: np.ndarray, sin: np.ndarray, half: np.ndarray, n: int = 5) -> np.ndarray:
    """(4, bodies, n * n): the terms ``c gu, s gv, s gu, c gv`` of :func:`_grid`'s points
    of each footprint, summed in _grid's order by the caller for bit-equal points."""
    g = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    gu = np.tile(g[None] * half[:, :1], n)  # meshgrid's first output, raveled
    gv = np.repeat(g[None] * half[:, 1:], n, axis=1)
    c, s = cos[:, None], sin[:, None]
    return np.stack([c * gu, s * gv, s * gu, c * gv])


def _grid(xy: np.ndarray, yaw: float, half: np.ndarray, n: int = 5) -> np.ndarray:
    """An n x n grid of points inside a footprint (xy)."""
    g = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    gu, gv = np.meshgrid(g * half[0], g * half[1])
    c, s = math.cos(yaw), math.sin(yaw)
    result: np.ndarray = np.c_[xy[0] + c * gu.ravel() - s * gv.ravel(), xy[1] + s * gu.ravel() + c * gv.ravel()]
    return result


def _pusher_axes(scene: _Scene, push: Push) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_pair_axes`` of the pusher (turned along its motion) against every body."""
    d = push.end - push.start
    yaw = math.atan2(float(d[1]), float(d[0])) if np.linalg.norm(d) > 0 else 0.0
    return _pair_axes(yaw, np.asarray(push.half), scene.yaw, scene.half)


def _pusher_hits(scene: _Scene, push: Push, axes: tuple[np.ndarray, np.ndarray, np.ndarray],
                 center: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    normals, ra, rb = axes
    gaps = _gaps_from(center, scene.xy[candidates], normals[candidates], ra[candidates],
                      rb[candidates])
    result: np.ndarray = (gaps < -CONTACT_GAP) & (scene.top[candidates] > push.z + HEIGHT_OVERLAP)
    return result


def simulate(bodies: Sequence[Body], pushes: Sequence[Push], *, step: float = 0.004,
             table_z: float = 0.0) -> list[Body]:
    """The bodies after the pushes, in order (see the module docstring); pure."""
    scene = _Scene(bodies, table_z)
    n = len(bodies)
    all_ids = np.arange(n)
    for push in pushes:
        start, end = np.asarray(push.start, float)[:2], np.asarray(push.end, float)[:2]
        length = float(np.linalg.norm(end - start))
        steps = max(1, math.ceil(length / step))
        delta = (end - start) / steps
        carried = scene.index.get(push.carry) if push.carry is not None else None
        pusher = _pusher_axes(scene, push)
        for k in range(1, steps + 1):
            center = start + delta * k
            moving = np.zeros(n, dtype=bool)
            if carried is not None:
                moving[carried] = True
            free = all_ids[~moving]
            moving[free[_pusher_hits(scene, push, pusher, center, free)]] = True
            # Whatever a moving body drives along moves too, down the chain (the set
            # reached does not depend on the order: one layer of the chain at a time).
            frontier = np.flatnonzero(moving)
            if len(frontier) and not moving.all():
                drives = scene.pushed(all_ids, all_ids, delta)
                while len(frontier):
                    frontier = np.flatnonzero(drives[frontier].any(axis=0) & ~moving)
                    moving[frontier] = True
            scene.xy[moving] += delta
            if moving.any():
                # Support changes only where a body and what it rests on move apart: a
                # moving body on a still one, or a still body on a moving one.
                on_moving, on_still = scene.rests_on(moving), scene.rests_on(~moving)
                scene.settle(np.flatnonzero((moving & on_still) | (~moving & on_moving)))
    return [scene.body(i) for i in range(n)]


# --------------------------------------------------------------------------- outcomes


@dataclass(frozen=True)
class Outcome:
    """What a candidate push is predicted to achieve."""

    pickable: frozenset[int]  # bodies pickable after it
    out_of_reach: frozenset[int]  # bodies it would drive out of the work area
    moved: frozenset[int]  # bodies it moves at all
    score: float


def in_work_area(body: Body, lo: Sequence[float], hi: Sequence[float],
                 radius: float | None = None, origin: Sequence[float] = (0.0, 0.0)) -> bool:
    """Whether the whole footprint lies in the box ``[lo, hi]`` and, if given, within
    ``radius`` of ``origin`` (the arm's radial reach)."""
    c, s = math.cos(body.yaw), math.sin(body.yaw)
    hx = abs(c) * body.half[0] + abs(s) * body.half[1]
    hy = abs(s) * body.half[0] + abs(c) * body.half[1]
    x, y = float(body.xy[0]), float(body.xy[1])
    if not (lo[0] <= x - hx and x + hx <= hi[0] and lo[1] <= y - hy and y + hy <= hi[1]):
        return False
    if radius is None:
        return True
    return math.hypot(x - origin[0], y - origin[1]) + math.hypot(hx, hy) <= radius


def evaluate(before: Sequence[Body], after: Sequence[Body],
             pickable: Callable[[Sequence[Body]], set[int] | frozenset[int]], *,
             lo: Sequence[float], hi: Sequence[float], radius: float | None = None,
             lost_weight: float = 10.0) -> Outcome:
    """Score a simulated push: bricks pickable after it, minus ``lost_weight`` per brick
    driven out of the work area (a lost brick costs more than any pick gains)."""
    moved = frozenset(a.id for a, b in zip(before, after, strict=True)
                      if np.linalg.norm(a.xy - b.xy) > 1e-6 or abs(a.bottom - b.bottom) > 1e-6)
    out = frozenset(b.id for b in after if b.id in moved and not in_work_area(b, lo, hi, radius))
    can = frozenset(pickable(after)) - out
    return Outcome(can, out, moved, float(len(can)) - lost_weight * len(out))
