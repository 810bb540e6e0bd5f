"""Splitting merged same-coloured bricks with the known footprints (2x2, 2x4).

Colour clustering (:mod:`perception.bricks`) cannot separate touching bricks
of one colour: they come out as one over-long or L-shaped "brick", and a
brick half hidden under a same-coloured one vanishes into it. The footprints
are known a priori, so a cluster is explained by the *fewest oriented
rectangles* of those sizes that cover its top-view points at their heights::

    pieces = split_cluster(points, table_z, context)   # [] when one brick explains it
    [(p.size, p.center, p.yaw, len(p.members)) for p in pieces]

How (all on arrays, deterministic):

1. *Top faces.* A point is on a top face when no point (of the cluster or of
   its surroundings) within ``top_radius`` rises more than ``top_rise`` above
   it; side faces, seen edge-on by the head camera, lie under a top edge.
2. *Plateaus.* Top points linked within ``link`` in the plane and ``link_dz``
   in height form a plateau: the top faces of one or more bricks at one level
   (a tilted face stays one plateau), processed from the highest down.
3. *Cover.* Each plateau is covered greedily by rectangles of the known sizes
   in a few candidate orientations (the plateau's hull edges and principal
   axes, modulo 90°), every placement on a 1.5 mm raster scored at once with
   integral images: points newly explained, minus the area left *unseen*
   (no point at or above the plateau there), minus a little area (so a 2x2
   explains a 2x2 blob). A placement is invalid where it would hide what the
   camera saw: points lower than the plateau (the table, other bricks) inside
   it, nor another object's top face at the plateau's height (two objects cannot
   fill one place). Orientations come from the plateau, then from the points
   still unexplained and from each separate blob of them (the outline of several
   bricks together shows none of their edges). Rectangles of one plateau do not
   overlap; one may lie under a higher plateau's (a brick under a brick).
4. *Fewest footprints.* Two pieces of one level, placed by different cover groups,
   whose points one 2x4 holds clear of that evidence are one 2x4 (a half-hidden 2x4
   shows as separate parts); a 2x4's visible end that a neighbour's footprint took
   is given back when clearly fewer points then lie outside their footprints
   (:mod:`perception.fit` places the rectangles).
5. *Members.* Every cluster point goes to the piece whose footprint (grown by
   a tolerance) holds it at a height it can have, else to the nearest piece.

A cluster one rectangle explains gives one piece; the caller may keep its
own measurement of such a brick.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES
from bt_clutter.perception.bricks import min_area_rect_yaw, wrap_half_pi
from bt_clutter.perception.fit import fit_rect
from bt_clutter.perception.regions import radius_components
from bt_clutter.perception.table import passthrough

# (size class, length, width) of the footprints a brick lying flat shows.
SHAPES: tuple[tuple[str, float, float], ...] = tuple(
    (name, dims[0], dims[1]) for name, dims in BRICK_SIZES.items())


@dataclass(frozen=True)
class SplitParams:
    """Tunables of :func:`split_cluster` (metres unless stated)."""

    top_radius: float = 0.004  # neighbourhood that decides whether a point is on a top face
    top_rise: float = 0.004  # ... a neighbour this much higher makes it a side-face point
    link: float = 0.006  # top points this close (xy) join one plateau
    link_dz: float = 0.004  # ... if their heights differ less than this
    cell: float = 0.0015  # raster of a placement's final fit
    search_cell: float = 0.0015  # coarser raster of the search over all placements
    inside_tolerance: float = 0.0015  # points this far outside a rectangle still count as in it
    absorb: float = 0.005  # leftover top points this close to a piece are its edge noise
    contra_shrink: float = 0.003  # lower points count against a rectangle this far inside it
    lower_by: float = 0.006  # "lower" means this much below the plateau's lowest point
    max_contra: int = 1  # lower points a rectangle may hide (stray pixels)
    blob_angles: int = 2  # orientations tried from each separate blob of unexplained points
    blob_min_points: int = 15  # ... of this many points at least (a sliver's outline says little)
    merge: bool = True  # merge pieces one 2x4 explains (fewest footprints)
    exchange: bool = True  # give a 2x4's visible end back from a neighbour's turned footprint
    misfit: float = 0.003  # a point this far outside its footprint does not fit it
    min_exchange_gain: int = 5  # an exchange must fit this many more points
    fit_outliers: int = 1  # stray points per side a refitted footprint may leave out
    foreign_rise: float = 0.004  # other objects' top faces up to this above a plateau forbid it
    seen_radius: float = 0.0025  # a point makes the area this close to it seen
    unseen_weight: float = 1.0  # points-equivalent penalty per unseen point-area
    point_area: float = 1.0e-5  # m² per point on a top face (3.2 mm pixel spacing)
    max_unseen: float = 0.45  # a rectangle may be at most this unseen
    group_link: float = 0.0  # same-coloured points this far apart are split apart (0: never)
    area_weight: float = 1e-3  # points-equivalent cost per point-area of footprint (Occam)
    min_points: int = 3  # fewer unexplained points do not call for another brick
    min_edge: float = 0.008  # hull edges shorter than this give no candidate angle
    max_assign: float = 0.015  # points farther than this from every piece are strays
    sliver_absorb: float = 0.008  # a few leftover points this close to a piece are its edge
    sliver_points: int = 0  # ... "a few": fewer than this (0: off)
    refine_step: float = 3.0  # degrees: first turn tried when refining a placement
    refine_rounds: int = 2  # turns tried at most (the step halves when none helps)
    refine_margin: float = 0.012  # a refined placement moves at most about this far


@dataclass(frozen=True)
class Piece:
    """One brick a cluster is split into."""

    size: str  # "2x2" | "2x4"
    center: np.ndarray  # (2,) footprint centre, world xy
    yaw: float  # long axis, in (-pi/2, pi/2]
    length: float
    width: float
    top_z: float  # highest point of its plateau
    members: np.ndarray  # indices into the cluster's points


@dataclass(frozen=True)
class _Rect:
    size: str
    center: np.ndarray
    yaw: float
    length: float
    width: float
    top_z: float
    floor_z: float  # lowest point of its plateau
    group: int = -1  # the cover group (plateau or leftover points) that placed it


def _rotate(xy: np.ndarray, yaw: float) -> np.ndarray:
    """World xy -> frame whose u axis points along ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([xy[:, 0] * c + xy[:, 1] * s, -xy[:, 0] * s + xy[:, 1] * c], axis=1)


def _disk(radius: int) -> np.ndarray:
    """Cell offsets (di, dj) of a disk of ``radius`` cells."""
    yy, xx = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    return np.argwhere((xx**2 + yy**2) <= radius**2) - radius


def _dilate(grid: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Binary dilation of ``grid`` by a symmetric structure given as cell offsets, zero
    beyond the border: what ``scipy.ndimage.binary_dilation`` computes, by OR-ing a dozen
    shifted slices (ten times faster on these small rasters)."""
    out = np.zeros_like(grid)
    n, m = grid.shape
    for di, dj in offsets.tolist():
        out[max(0, di):n + min(0, di), max(0, dj):m + min(0, dj)] |= \
            grid[max(0, -di):n + min(0, -di), max(0, -dj):m + min(0, -dj)]
    return out


def _unrotate(uv: np.ndarray, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([uv[0] * c - uv[1] * s, uv[0] * s + uv[1] * c])


def top_face_mask(points: np.ndarray, others: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Points with nothing within ``top_radius`` (xy) rising ``top_rise`` above them."""
    pts = np.asarray(points, float)
    return _top_faces(np.concatenate([pts, np.asarray(others, float).reshape(-1, 3)]),
                      prm)[:len(pts)]


def _top_faces(allp: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Top-face flag of every row of ``allp`` (see :func:`top_face_mask`)."""
    pairs = cKDTree(allp[:, :2]).query_pairs(prm.top_radius, output_type="ndarray")
    out = np.ones(len(allp), dtype=bool)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        dz = allp[j, 2] - allp[i, 2]
        out[np.r_[i[dz > prm.top_rise], j[-dz > prm.top_rise]]] = False
    return out


def plateaus(points: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Plateau label of each (top) point: components linked in xy and in height."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    scale = prm.link / prm.link_dz
    return radius_components(np.c_[points[:, :2], points[:, 2] * scale], prm.link)


def _levels(top: np.ndarray, labels: np.ndarray, prm: SplitParams) -> np.ndarray:
    """Plateaus at one height (median within ``link_dz``) join: one brick's top face
    can show in several pieces around something lying on it."""
    if len(labels) == 0:
        return labels
    k = int(labels.max()) + 1
    med = np.array([float(np.median(top[labels == i, 2])) for i in range(k)])
    order = np.argsort(med)
    group = np.zeros(k, dtype=np.int64)
    g = 0
    for a, b in zip(order[:-1], order[1:], strict=True):
        group[b] = g = g + int(med[b] - med[a] > prm.link_dz)
    group[order[0]] = 0
    return group[labels]


def candidate_angles(xy: np.ndarray, prm: SplitParams, limit: int = 6) -> list[float]:
    """Orientations (modulo 90°, in [0, pi/2)) worth trying: long hull edges, principal axes."""
    found: list[tuple[float, float]] = []  # (weight, angle)
    if len(xy) >= 3:
        try:
            hull = xy[ConvexHull(xy).vertices]
        except (QhullError, ValueError):
            hull = xy
        edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        for e, n in zip(edges, lengths, strict=True):
            if n >= prm.min_edge:
                found.append((float(n), math.atan2(e[1], e[0]) % (math.pi / 2)))
        cov = np.cov((xy - xy.mean(0)).T)
        _, vecs = np.linalg.eigh(cov)
        found.append((0.0, math.atan2(vecs[1, 1], vecs[0, 1]) % (math.pi / 2)))
    if not found:
        return [0.0]
    merged: list[list[float]] = []  # [weight, angle]
    for w, a in sorted(found, key=lambda t: -t[0]):
        for m in merged:
            d = abs(a - m[1]) % (math.pi / 2)
            if min(d, math.pi / 2 - d) < math.radians(4.0):
                m[0] += w
                break
        else:
            merged.append([w, a])
    merged.sort(key=lambda m: -m[0])
    return [m[1] for m in merged[:limit]]


def blob_angles(xy: np.ndarray, prm: SplitParams, limit: int = 3) -> list[float]:
    """Candidate orientations of ``xy`` and of each of its blobs (points linked within
    ``link``): the outline of several separate bricks together shows none of their
    edges, each blob's outline shows its own brick's."""
    angles = candidate_angles(xy, prm, limit=limit)
    if len(xy) < 2 * prm.min_points:
        return angles
    blobs = radius_components(xy, prm.link)
    for b in range(int(blobs.max()) + 1):
        part = xy[blobs == b]
        if len(part) < prm.blob_min_points or len(part) == len(xy):
            continue
        for a in candidate_angles(part, prm, limit=prm.blob_angles):
            d = np.abs(np.asarray(angles) - a) % (math.pi / 2)
            if np.min(np.minimum(d, math.pi / 2 - d)) >= math.radians(1.0):
                angles.append(a)
    return angles


class _Raster:
    """Counts of point sets on a grid in one orientation, with window sums."""

    def __init__(self, yaw: float, origin: np.ndarray, shape: tuple[int, int], cell: float) -> None:
        self.yaw, self.origin, self.shape, self.cell = yaw, origin, shape, cell

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # _rotate's arithmetic, one coordinate at a time (no (n, 2) temporaries).
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y = xy[:, 0], xy[:, 1]
        i = np.floor((x * c + y * s - self.origin[0]) / self.cell).astype(np.int64)
        j = np.floor((-x * s + y * c - self.origin[1]) / self.cell).astype(np.int64)
        ok = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        return i, j, ok

    def counts(self, xy: np.ndarray,
               cells: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Points per cell; ``cells``: ``self.cells(xy)`` when the caller has it already."""
        if not len(xy):
            return np.zeros(self.shape, dtype=np.int64)
        i, j, ok = self.cells(xy) if cells is None else cells
        flat = np.bincount(i[ok] * self.shape[1] + j[ok], minlength=self.shape[0] * self.shape[1])
        return flat.reshape(self.shape)

    @staticmethod
    def integral(grid: np.ndarray, pad: int = 0) -> np.ndarray:
        """Summed-area table with a zero first row/column, padded by ``pad`` cells of
        edge values on every side (window sums may then reach outside the grid).
        Integer counts: exact sums, and cheaper than floats on the large search rasters."""
        n, m = grid.shape
        out = np.zeros((n + 1 + 2 * pad, m + 1 + 2 * pad), dtype=np.int32)
        inner = out[pad + 1:pad + 1 + n, pad + 1:pad + 1 + m]
        np.cumsum(grid, axis=0, out=inner)
        np.cumsum(inner, axis=1, out=inner)
        if pad:  # edge values: sums stop growing beyond the grid
            out[pad + 1 + n:, :] = out[pad + n, :]
            out[:, pad + 1 + m:] = out[:, pad + m:pad + m + 1]
        return out

    @staticmethod
    def windows(integral: np.ndarray, pad: int, n: tuple[int, int], off: int,
                di: int, dj: int, start: tuple[int, int] = (0, 0)) -> np.ndarray:
        """Sums over [i + off, i + off + di) x [j + off, j + off + dj) for every window
        origin (i, j) in [start, start + n), by slicing a padded summed-area table."""
        a0, b0 = pad + off + start[0], pad + off + start[1]
        a1, b1 = a0 + di, b0 + dj
        return (integral[a1:a1 + n[0], b1:b1 + n[1]] - integral[a0:a0 + n[0], b1:b1 + n[1]]
                - integral[a1:a1 + n[0], b0:b0 + n[1]] + integral[a0:a0 + n[0], b0:b0 + n[1]])


def _inside_rect(xy: np.ndarray, r: _Rect, grow: float = 0.0) -> np.ndarray:
    uv = _rotate(xy - r.center, r.yaw)
    return (np.abs(uv[:, 0]) <= r.length / 2 + grow) & (np.abs(uv[:, 1]) <= r.width / 2 + grow)


def _outside_distance(xy: np.ndarray, r: _Rect) -> np.ndarray:
    uv = np.abs(_rotate(xy - r.center, r.yaw))
    d = np.maximum(uv - np.array([r.length / 2, r.width / 2]), 0.0)
    return np.hypot(d[:, 0], d[:, 1])


# Cells of padding around a raster's summed-area tables (window offsets reach this far).
PAD = 4


class _Frame:
    """One candidate orientation of a plateau's cover: its raster and evidence sums."""

    def __init__(self, angle: float, xy: np.ndarray, lower: np.ndarray, seen: np.ndarray,
                 prm: SplitParams, span: float | None = None, cell: float | None = None,
                 ) -> None:
        cell = prm.cell if cell is None else cell
        if span is None:  # room for any footprint holding one of ``xy``
            span = max(max(s[1], s[2]) for s in SHAPES) + 0.01
        lo, hi = xy.min(0) - 1.5 * span, xy.max(0) + 1.5 * span
        lower = lower[passthrough(lower, lo, hi)]
        seen = seen[passthrough(seen, lo, hi)]
        uv = _rotate(xy, angle)
        origin = uv.min(0) - span
        n_u, n_v = (int(v) for v in np.ceil((uv.max(0) + span - origin) / cell) + 1)
        shape = (n_u, n_v)
        self.ras = _Raster(angle, origin, shape, cell)
        seen_grid = self.ras.counts(seen) > 0
        seen_grid = _dilate(seen_grid, _disk(max(1, round(prm.seen_radius / cell))))
        self.pad = PAD
        self.contra = self.ras.integral(self.ras.counts(lower[:, :2]), PAD)
        self.seen = self.ras.integral(seen_grid, PAD)
        self._taken_ids: list[int] = []
        self._taken_mask = np.zeros((0, 0), dtype=bool)
        self._taken_int: np.ndarray | None = None

    def centers(self, i0: int, i1: int, j0: int, j1: int) -> np.ndarray:
        """World xy of the centres of cells [i0, i1) x [j0, j1) (row-major)."""
        ras = self.ras
        ci, cj = np.mgrid[i0:i1, j0:j1]
        cu = (ci.ravel() + 0.5) * ras.cell + ras.origin[0]
        cv = (cj.ravel() + 0.5) * ras.cell + ras.origin[1]
        c, s = math.cos(ras.yaw), math.sin(ras.yaw)
        return np.stack([cu * c - cv * s, cu * s + cv * c], axis=1)

    def _taken(self, rects: Sequence[_Rect], prm: SplitParams) -> np.ndarray:
        """Summed-area table of the cells inside ``rects`` (kept between calls: the
        list only grows during a cover)."""
        ids = [id(r) for r in rects]
        ras = self.ras
        if (self._taken_ids != ids[:len(self._taken_ids)]
                or self._taken_mask.shape != ras.shape):
            self._taken_ids, self._taken_mask = [], np.zeros(ras.shape, dtype=bool)
        if self._taken_int is None or len(self._taken_ids) != len(ids):
            for r in rects[len(self._taken_ids):]:
                # Only the cells around the rectangle can be inside it.
                c, s = math.cos(r.yaw), math.sin(r.yaw)
                corners = r.center + np.array([[u * r.length / 2 * c - v * r.width / 2 * s,
                                                u * r.length / 2 * s + v * r.width / 2 * c]
                                               for u in (-1, 1) for v in (-1, 1)])
                i, j, _ = ras.cells(corners)
                i0, i1 = max(0, int(i.min()) - 1), min(ras.shape[0], int(i.max()) + 2)
                j0, j1 = max(0, int(j.min()) - 1), min(ras.shape[1], int(j.max()) + 2)
                if i0 >= i1 or j0 >= j1:
                    continue
                block = self.centers(i0, i1, j0, j1)
                inside = _inside_rect(block, r, -ras.cell).reshape(i1 - i0, j1 - j0)
                self._taken_mask[i0:i1, j0:j1] |= inside
            self._taken_ids = ids
            self._taken_int = ras.integral(self._taken_mask, self.pad)
        return self._taken_int

    def best(self, left: np.ndarray, side: np.ndarray, mine: Sequence[_Rect], top_z: float,
             floor_z: float, prm: SplitParams,
             shapes: Sequence[tuple[str, float, float]] | None = None,
             ) -> tuple[float, _Rect] | None:
        """The best valid placement of any known footprint in this orientation: it must
        explain some of the plateau's own points ``left``; ``side`` points add weight."""
        ras = self.ras
        pad = self.pad
        left_cells = ras.cells(left)
        new_int = ras.integral(ras.counts(left, left_cells), pad)
        side_int = ras.integral(ras.counts(side), pad) if len(side) else None
        cell = ras.cell
        g = round(prm.inside_tolerance / cell)
        k = round(prm.contra_shrink / cell)
        # Only windows that can hold one of ``left``: origins near their cells.
        li, lj, _ = left_cells
        lo_i, hi_i, lo_j, hi_j = int(li.min()), int(li.max()), int(lj.min()), int(lj.max())
        taken_int = self._taken(mine, prm) if mine else None
        point_cells = prm.point_area / cell ** 2
        best: tuple[float, _Rect] | None = None
        placements = ([(size, du, dv) for size, length, width in SHAPES
                       for du, dv in (((length, width), (width, length)) if length != width
                                      else ((length, width),))]
                      if shapes is None else list(shapes))
        for size, du, dv in placements:
            di, dj = round(du / cell), round(dv / cell)
            i_a = max(0, lo_i - di - g + 1)
            j_a = max(0, lo_j - dj - g + 1)
            n = (min(ras.shape[0] - di, hi_i + g) - i_a + 1,
                 min(ras.shape[1] - dj, hi_j + g) - j_a + 1)
            if n[0] < 1 or n[1] < 1:
                continue
            at = (i_a, j_a)
            new = _Raster.windows(new_int, pad, n, -g, di + 2 * g, dj + 2 * g, at)
            ok_new = new >= prm.min_points
            if not ok_new.any():
                continue
            if side_int is not None:
                new = new + _Raster.windows(side_int, pad, n, -g, di + 2 * g, dj + 2 * g, at)
            contra = _Raster.windows(self.contra, pad, n, k, di - 2 * k, dj - 2 * k, at)
            inner_area = float((di - 2) * (dj - 2))
            unseen = inner_area - _Raster.windows(self.seen, pad, n, 1, di - 2, dj - 2, at)
            ok = (contra <= prm.max_contra) & (unseen <= prm.max_unseen * inner_area) & ok_new
            if taken_int is not None:
                ok &= _Raster.windows(taken_int, pad, n, 0, di, dj, at) <= 0.1 * di * dj
            if not ok.any():
                continue
            gain = new - prm.unseen_weight * unseen / point_cells - prm.area_weight * di * dj / point_cells
            gain = np.where(ok, gain, -np.inf)
            b = int(np.argmax(gain))
            if best is not None and gain.flat[b] <= best[0]:
                continue
            bi, bj = divmod(b, n[1])
            cu = ras.origin[0] + (i_a + bi + di / 2) * ras.cell
            cv = ras.origin[1] + (j_a + bj + dj / 2) * ras.cell
            yaw = ras.yaw if du >= dv else ras.yaw + math.pi / 2
            best = (float(gain.flat[b]), _Rect(size, _unrotate(np.array([cu, cv]), ras.yaw),
                                              wrap_half_pi(yaw), max(du, dv), min(du, dv),
                                              top_z, floor_z))
        return best


def _refine(best: tuple[float, _Rect], lower: np.ndarray, seen: np.ndarray, left: np.ndarray,
            side: np.ndarray, mine: Sequence[_Rect], top_z: float, floor_z: float,
            prm: SplitParams) -> tuple[float, _Rect]:
    """Turn the chosen placement's orientation a few degrees either way while that
    explains more (candidate angles come from outlines that several bricks share)."""
    step = math.radians(prm.refine_step)
    coarse = best
    best = (-math.inf, best[1])
    for round_ in range(prm.refine_rounds):
        r = best[1]
        a0 = r.yaw
        improved = False
        c, s_ = math.cos(a0), math.sin(a0)
        corners = r.center + np.array([[u * r.length / 2 * c - v * r.width / 2 * s_,
                                        u * r.length / 2 * s_ + v * r.width / 2 * c]
                                       for u in (-1, 1) for v in (-1, 1)])
        lo, hi = corners.min(0) - 3 * prm.refine_margin, corners.max(0) + 3 * prm.refine_margin
        near_lower = lower[passthrough(lower, lo, hi)]
        near_seen = seen[passthrough(seen, lo, hi)]
        # The coarse pick at the fine raster first, then turned either way.
        for a in ((a0,) if round_ == 0 else ()) + (a0 - step, a0 + step):
            local = _Frame(a, corners, near_lower, near_seen, prm, span=prm.refine_margin)
            found = local.best(left, side, mine, top_z, floor_z, prm,
                               shapes=[(r.size, r.length, r.width)])
            if found is not None and found[0] > best[0] + 1e-9:
                best, improved = found, True
        if not improved:
            if step <= math.radians(1.0):
                break
            step /= 2
    if best[0] == -math.inf:  # no valid fit at the fine raster: keep the search's pick
        return coarse
    return best


def _cover_plateau(top: np.ndarray, lower: np.ndarray, seen: np.ndarray,
                   placed: list[_Rect], prm: SplitParams,
                   side: np.ndarray | None = None) -> list[_Rect]:
    """Greedy cover of one plateau's top points by known footprints (see module doc).

    ``side``: points the plateau's bricks may own below their tops (side faces);
    they count towards a placement, so a footprint lines up with its brick's
    side faces, but the cover ends when the top points are explained.
    Orientations come from the whole plateau and, each round, from the points
    still unexplained (whose outline shows the next brick's edges)."""
    xy = top[:, :2]
    side_xy = np.zeros((0, 2)) if side is None else side[:, :2]
    top_z, floor_z = float(top[:, 2].max()), float(top[:, 2].min())
    frames: dict[int, _Frame] = {}

    def frame(angle: float) -> _Frame:
        key = round(math.degrees(angle) * 4) % 360  # quarter-degree bins, modulo 90 degrees
        if key not in frames:
            frames[key] = _Frame(angle, xy, near_lower, near_seen, prm, cell=prm.search_cell)
        return frames[key]

    # Every frame of this plateau keeps the same neighbourhood of ``lower``/``seen``:
    # cut it once here (each frame's own cut then runs on the few points left).
    span = max(max(s[1], s[2]) for s in SHAPES) + 0.01
    lo, hi = xy.min(0) - 1.5 * span, xy.max(0) + 1.5 * span
    near_lower = lower[passthrough(lower, lo, hi)]
    near_seen = seen[passthrough(seen, lo, hi)]
    explained = np.zeros(len(top), dtype=bool)
    side_done = np.zeros(len(side_xy), dtype=bool)
    mine: list[_Rect] = []
    # Pieces already placed at this height are solid: a new footprint may not overlap them.
    level = [r for r in placed if abs(r.top_z - top_z) < BRICK_HEIGHT / 2]
    while (~explained).sum() >= prm.min_points:
        left, left_side = xy[~explained], side_xy[~side_done]
        angles = blob_angles(left, prm)
        best: tuple[float, _Rect] | None = None
        for a in angles:
            found = frame(a).best(left, left_side, level + mine, top_z, floor_z, prm)
            if found is not None and (best is None or found[0] > best[0]):
                best = found
        if best is None:
            break
        best = _refine(best, lower, seen, left, left_side, level + mine, top_z, floor_z, prm)
        mine.append(best[1])
        explained |= _outside_distance(xy, best[1]) <= prm.absorb
        side_done |= _outside_distance(side_xy, best[1]) <= prm.inside_tolerance
    placed.extend(mine)
    return mine


def split_cluster(points: np.ndarray, table_z: float, context: np.ndarray | None = None,
                  params: SplitParams | None = None) -> list[Piece]:
    """The bricks (pieces) of a same-coloured cluster (``points``, world frame): one piece
    when one known footprint explains it, ``[]`` when none fits at all. ``context``: the
    points around it (other objects and the table): lower ones forbid a footprint,
    higher ones may hide part of one. Points farther than ``max_assign`` from every
    piece (stray pixels) belong to none."""
    prm = params or SplitParams()
    pts = np.asarray(points, float).reshape(-1, 3)
    ctx = np.zeros((0, 3)) if context is None else np.asarray(context, float).reshape(-1, 3)
    if len(pts) < prm.min_points:
        return []
    everything = np.concatenate([pts, ctx])
    tops = _top_faces(everything, prm)
    top = pts[tops[:len(pts)]]
    labels = _levels(top, plateaus(top, prm), prm)
    placed: list[_Rect] = []
    # Other objects' top faces: where one shows, no brick of this cluster lies at its height.
    foreign = tops.copy()
    foreign[:len(pts)] = False
    groups = [top[labels == k] for k in range(int(labels.max()) + 1)] if len(labels) else []
    for g, plate in enumerate(sorted(groups, key=lambda g: -float(g[:, 2].max()))):
        _cover_group(plate, everything, placed, prm, pts, foreign, group_id=g)
    # Bricks seen only by a sliver of side face (under a brick of another colour)
    # show no top face: what no piece explains yet is covered in a second pass.
    left = pts[~_explained(pts, placed, prm)]
    if len(left) >= prm.min_points:
        comp = radius_components(np.c_[left[:, :2], left[:, 2] * prm.link / prm.link_dz * 0.25],
                                 prm.link)
        for k in range(int(comp.max()) + 1):
            group = left[comp == k]
            if placed and len(group) < prm.sliver_points:
                # A few points just beyond a piece are more likely its own edge.
                gap = min(float(_outside_distance(group[:, :2], r).min()) for r in placed)
                if gap <= prm.sliver_absorb:
                    continue
            _cover_group(group, everything, placed, prm, foreign=foreign,
                         group_id=len(groups) + k)
    if not placed:
        return []
    if prm.merge:
        placed = _merge(pts, placed, everything, tops, prm)
    if prm.exchange:
        placed = _exchange(pts, placed, everything, tops, prm)
    return _assign(pts, placed, prm)


def _explained(pts: np.ndarray, rects: Sequence[_Rect], prm: SplitParams) -> np.ndarray:
    """Points within ``absorb`` of a rectangle, at a height its brick can have."""
    out = np.zeros(len(pts), dtype=bool)
    for r in rects:
        out |= ((_outside_distance(pts[:, :2], r) <= prm.absorb)
                & (pts[:, 2] <= r.top_z + prm.top_rise)
                & (pts[:, 2] >= r.floor_z - BRICK_HEIGHT - prm.top_rise))
    return out


def _cover_group(group: np.ndarray, everything: np.ndarray, placed: list[_Rect],
                 prm: SplitParams, cluster: np.ndarray | None = None,
                 foreign: np.ndarray | None = None, group_id: int = -1) -> None:
    """Cover one group of points (a plateau, or leftover points) unless higher pieces
    already explain it (their edges); ``cluster`` offers side-face points. ``foreign``
    flags the rows of ``everything`` that are other objects' top faces: at the group's
    height they forbid a footprint as lower points do (two objects cannot fill one
    place); only higher ones may hide part of it."""
    if len(group) < prm.min_points:
        return
    top_z, floor_z = float(group[:, 2].max()), float(group[:, 2].min())
    # Evidence beyond any footprint holding one of the group's points is irrelevant.
    reach = 2 * max(max(sh[1], sh[2]) for sh in SHAPES)
    lo, hi = group[:, :2].min(0) - reach, group[:, :2].max(0) + reach
    close = passthrough(everything, lo, hi)
    near = everything[close]
    low = near[:, 2] < floor_z - prm.lower_by
    if foreign is not None and prm.foreign_rise > 0:
        low |= foreign[close] & (near[:, 2] < top_z + prm.foreign_rise)
    lower = near[low]
    seen = near[near[:, 2] >= floor_z - prm.lower_by, :2]
    if placed:
        group = group[~_explained(group, placed, prm)]
        if len(group) < prm.min_points:
            return
    side = None
    if cluster is not None:
        z = cluster[:, 2]
        side = cluster[(z < floor_z - prm.top_rise) & (z > floor_z - BRICK_HEIGHT - prm.top_rise)
                       & (z <= top_z)]
        if placed and len(side):
            side = side[~_explained(side, placed, prm)]
    first = len(placed)
    _cover_plateau(group, lower, seen, placed, prm, side)
    placed[first:] = [replace(r, group=group_id) for r in placed[first:]]


def _owners(pts: np.ndarray, rects: Sequence[_Rect], prm: SplitParams) -> np.ndarray:
    """Index of the rectangle owning each point (-1: a stray), as :func:`_assign` gives."""
    dist = np.stack([_outside_distance(pts[:, :2], r) for r in rects], axis=1)
    fits = np.stack([(pts[:, 2] <= r.top_z + prm.top_rise)
                     & (pts[:, 2] >= r.floor_z - BRICK_HEIGHT - prm.top_rise) for r in rects], axis=1)
    cost = dist + np.where(fits, 0.0, prm.absorb)  # a height it cannot have counts as 5 mm
    # Among pieces that hold a point, the highest one sees it (it hides what is under it).
    holding = (dist <= prm.inside_tolerance) & fits
    tops = np.array([r.top_z for r in rects])
    owner = np.where(holding.any(1), np.argmax(np.where(holding, tops[None, :], -np.inf), axis=1),
                     np.argmin(cost, axis=1))
    owner[dist[np.arange(len(pts)), owner] > prm.max_assign] = -1
    return owner


def _assign(pts: np.ndarray, rects: Sequence[_Rect], prm: SplitParams) -> list[Piece]:
    """Every point to the piece that can hold it (footprint and height), else the nearest."""
    owner = _owners(pts, rects, prm)
    pieces = []
    for k, r in enumerate(rects):
        members = np.flatnonzero(owner == k)
        if len(members) == 0:
            continue
        pieces.append(Piece(r.size, r.center, r.yaw, r.length, r.width, r.top_z, members))
    return pieces


def _merge(pts: np.ndarray, rects: list[_Rect], everything: np.ndarray, tops: np.ndarray,
           prm: SplitParams) -> list[_Rect]:
    """Fewest footprints: two pieces of one level whose points one 2x4 holds, clear of
    top faces lower than them and of other objects' top faces at their height
    (:mod:`perception.fit`), become that 2x4 -- the greedy cover explains a half-hidden
    2x4 by its smallest visible parts (each group of points is covered on its own).
    Pieces one cover group placed side by side stay apart: that cover weighed one 2x4
    over both and found two bricks (two 2x2s touching square-on look like a 2x4 when
    nothing else is known). Only top faces forbid (``tops`` flags them): the
    oblique camera sees side faces under an overhang. Repeated while a merge is found,
    tightest fit first."""
    foreign = tops.copy()
    foreign[:len(pts)] = False
    length, width = BRICK_SIZES["2x4"][0], BRICK_SIZES["2x4"][1]
    rects = list(rects)
    while len(rects) > 1:
        owner = _owners(pts, rects, prm)
        found: tuple[float, int, int, _Rect] | None = None
        for i in range(len(rects)):
            for j in range(i + 1, len(rects)):
                a, b = rects[i], rects[j]
                if (a.size == b.size == "2x4" or a.group == b.group
                        or abs(a.top_z - b.top_z) > BRICK_HEIGHT / 2
                        or float(np.hypot(*(a.center - b.center))) > length + prm.absorb):
                    continue
                mine = ((owner == i) & (_outside_distance(pts[:, :2], a) <= prm.absorb)
                        | (owner == j) & (_outside_distance(pts[:, :2], b) <= prm.absorb))
                xy = pts[mine, :2]
                if len(xy) < prm.min_points:
                    continue
                top, floor = max(a.top_z, b.top_z), min(a.floor_z, b.floor_z)
                bad = _forbidding(everything, tops, foreign, xy, top, floor, prm)
                fit = fit_rect(xy, length, width, bad,
                               [a.yaw, b.yaw, min_area_rect_yaw(xy)],
                               tolerance=prm.inside_tolerance, shrink=prm.contra_shrink,
                               max_forbidden=prm.max_contra)
                if fit is None:
                    continue
                merged = _Rect("2x4", fit.center, fit.yaw, length, width, top, floor)
                if _crowds(merged, [r for k, r in enumerate(rects) if k not in (i, j)]):
                    continue  # it would fill a place another brick of its layer holds
                if found is None or fit.spare < found[0]:
                    found = (fit.spare, i, j, merged)
        if found is None:
            break
        _, i, j, merged = found
        rects = [r for k, r in enumerate(rects) if k not in (i, j)] + [merged]
    return rects


# A merged 2x4 may overlap another brick of its layer by this share of its area at most.
MAX_MERGE_OVERLAP = 0.1


def _crowds(r: _Rect, others: Sequence[_Rect]) -> bool:
    """Whether ``r`` fills much of a place a brick of its layer among ``others`` holds."""
    grid = _rect_grid(r)
    return any(abs(o.top_z - r.top_z) < BRICK_HEIGHT / 2
               and _inside_rect(grid, o).mean() > MAX_MERGE_OVERLAP for o in others)


def _forbidding(everything: np.ndarray, tops: np.ndarray, foreign: np.ndarray, xy: np.ndarray,
                top: float, floor: float, prm: SplitParams) -> np.ndarray:
    """Top-view points that forbid a footprint of a brick at ``floor``..``top`` holding
    ``xy``: top faces lower than it, and other objects' top faces at its height."""
    reach = BRICK_SIZES["2x4"][0]
    lo, hi = xy.min(0) - reach, xy.max(0) + reach
    near = passthrough(everything, lo, hi)
    z = everything[:, 2]
    bad = near & tops & ((z < floor - prm.lower_by) | foreign & (z < top + prm.foreign_rise))
    return everything[bad, :2]


def _misfits(pts: np.ndarray, rects: Sequence[_Rect], prm: SplitParams) -> int:
    """Points lying more than ``misfit`` outside the footprint that owns them: a footprint
    turned or shifted off its brick leaves its brick's corners out."""
    owner = _owners(pts, rects, prm)
    out = 0
    for k, r in enumerate(rects):
        out += int((_outside_distance(pts[owner == k, :2], r) > prm.misfit).sum())
    return out


def _exchange(pts: np.ndarray, rects: list[_Rect], everything: np.ndarray, tops: np.ndarray,
              prm: SplitParams) -> list[_Rect]:
    """The greedy cover may give a 2x2's neighbour the visible end of the 2x4 the 2x2
    belongs to (the neighbour's footprint then sits turned off its own brick): each 2x2
    is tried as one half of a 2x4 taking those points over, the neighbour refitted to
    what is left (:func:`_extension_trials`); a trial is kept when clearly fewer points
    lie outside their footprints (:func:`_misfits`). (Trying each 2x4 as two 2x2s the
    same way splits whole visible 2x4s: their side faces and strays misfit either way.)"""
    ev = _Evidence(pts, everything, tops)
    for _ in range(len(rects)):
        before = _misfits(pts, rects, prm)
        if before < prm.min_exchange_gain:
            break
        owner = _owners(pts, rects, prm)
        best: tuple[int, list[_Rect]] | None = None
        for trial in _extension_trials(ev, rects, owner, prm):
            gain = before - _misfits(pts, trial, prm)
            if gain >= prm.min_exchange_gain and (best is None or gain > best[0]):
                best = (gain, trial)
        if best is None:
            break
        rects = best[1]
    return rects


class _Evidence:
    """A cluster's points with the context that forbids footprints (see :func:`_forbidding`)."""

    def __init__(self, pts: np.ndarray, everything: np.ndarray, tops: np.ndarray) -> None:
        self.pts, self.xy, self.everything, self.tops = pts, pts[:, :2], everything, tops
        self.own_top = tops[:len(pts)]
        self.foreign = tops.copy()
        self.foreign[:len(pts)] = False

    def forbid(self, xy: np.ndarray, top: float, floor: float, prm: SplitParams) -> np.ndarray:
        return _forbidding(self.everything, self.tops, self.foreign, xy, top, floor, prm)

    def level_tops(self, r: _Rect, prm: SplitParams) -> np.ndarray:
        """Its own top faces at ``r``'s level (side faces of bricks on it would pull a
        fit off)."""
        z = self.pts[:, 2]
        return self.own_top & (z <= r.top_z + prm.top_rise) & (z >= r.floor_z - prm.link_dz)


def _extension_trials(ev: _Evidence, rects: list[_Rect], owner: np.ndarray,
                      prm: SplitParams) -> Iterator[list[_Rect]]:
    length, width = BRICK_SIZES["2x4"][0], BRICK_SIZES["2x4"][1]
    xy = ev.xy
    for q, rq in enumerate(rects):
        if rq.size != "2x2":
            continue
        level = ev.level_tops(rq, prm)
        for turn in (0.0, math.pi / 2, math.pi, 1.5 * math.pi):
            d = np.array([math.cos(rq.yaw + turn), math.sin(rq.yaw + turn)])
            ext = _Rect("2x4", rq.center + d * (length - width) / 2, rq.yaw + turn,
                        length, width, rq.top_z, rq.floor_z)
            take = level & (_outside_distance(xy, ext) <= prm.inside_tolerance)
            if not take.any() or not np.any(take & (owner >= 0) & (owner != q)):
                continue
            fit = fit_rect(xy[take], length, width,
                           ev.forbid(xy[take], rq.top_z, rq.floor_z, prm),
                           [rq.yaw + math.radians(t) for t in (0, -2, 2, -4, 4)]
                           + [min_area_rect_yaw(xy[take])], tolerance=prm.inside_tolerance,
                           shrink=prm.contra_shrink, max_forbidden=prm.max_contra,
                           outliers=prm.fit_outliers)
            if fit is None:
                continue
            new = _Rect("2x4", fit.center, fit.yaw, length, width, rq.top_z, rq.floor_z)
            trial = [new]
            losers = set(owner[take].tolist())
            for k, r in enumerate(rects):
                if k == q:
                    continue
                if k in losers and abs(r.top_z - rq.top_z) < BRICK_HEIGHT / 2:
                    rest = ((owner == k) & ev.own_top
                            & ~(_outside_distance(xy, new) <= prm.inside_tolerance))
                    refit = _refit(xy[rest], r, ev, prm)
                    if refit is None:
                        continue  # nothing of it is left: the 2x4 explains it
                    r = refit
                trial.append(r)
            if not _crowds(new, trial[1:]):
                yield trial


def _refit(xy: np.ndarray, r: _Rect, ev: _Evidence, prm: SplitParams) -> _Rect | None:
    """The smallest known footprint holding ``xy`` (what is left of ``r``'s points), clear
    of forbidding points; ``r`` itself when none fits, ``None`` when too little is left."""
    if len(xy) < prm.min_points:
        return None
    bad = ev.forbid(xy, r.top_z, r.floor_z, prm)
    for size, length, width in sorted(SHAPES, key=lambda sh: sh[1] * sh[2]):
        fit = fit_rect(xy, length, width, bad, [r.yaw, min_area_rect_yaw(xy)],
                       tolerance=prm.inside_tolerance, shrink=prm.contra_shrink,
                       max_forbidden=prm.max_contra, outliers=prm.fit_outliers)
        if fit is not None:
            return _Rect(size, fit.center, fit.yaw, length, width, r.top_z, r.floor_z)
    return r


def _rect_grid(r: _Rect, n: int = 7) -> np.ndarray:
    """``n`` x ``n`` sample points evenly inside a rectangle (world xy)."""
    g = (np.arange(n) + 0.5) / n - 0.5
    gu, gv = np.meshgrid(g * r.length, g * r.width)
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    return np.c_[r.center[0] + c * gu.ravel() - s * gv.ravel(),
                 r.center[1] + s * gu.ravel() + c * gv.ravel()]


# --------------------------------------------------------------------------- whole regions


@dataclass(frozen=True)
class Segmentation:
    """Bricks of one region: a label per point (-1: none) and the piece behind each label
    when the footprint model split its colour (absent: one brick, measured as is)."""

    labels: np.ndarray
    pieces: dict[int, Piece]


def _fits_one_footprint(xy: np.ndarray, z: np.ndarray, tolerance: float) -> bool:
    """A single blob no larger than a 2x4, in one layer: one brick, nothing to split."""
    if len(xy) < 3 or float(z.max() - z.min()) > BRICK_HEIGHT + tolerance:
        return False
    uv = _rotate(xy, min_area_rect_yaw(xy))
    size = np.sort(uv.max(0) - uv.min(0))[::-1]
    length, width = max(s[1] for s in SHAPES), max(s[2] for s in SHAPES)
    return bool(size[0] <= length + tolerance and size[1] <= width + tolerance)


# Point sets that differ by less than this everywhere are the same still bricks (m):
# resting bricks settle by a few hundredths of a millimetre between observations.
CACHE_TOLERANCE = 0.001


def _cached(cache: dict[Any, list[tuple[np.ndarray, list[Piece]]]], color: str,
            points: np.ndarray) -> list[Piece] | None:
    for seen, pieces in cache.get((color, len(points)), []):
        if float(np.abs(seen - points).max()) < CACHE_TOLERANCE:
            return pieces
    return None


def segment_region(points: np.ndarray, colors: np.ndarray, components: np.ndarray,
                   color_names: Sequence[str], fallback: np.ndarray, table: np.ndarray,
                   params: SplitParams | None = None,
                   cache: dict[Any, Any] | None = None) -> Segmentation:
    """Split a region's colour components into bricks with the footprint model.

    ``components``: colour-cluster label per point, however small (-1: none);
    ``color_names``: the palette colour of each component; ``fallback``: the
    colour clustering's own brick labels, kept for a colour nothing fits;
    ``table``: table points around the region (the model's free space).
    ``cache`` remembers the pieces of each colour's point set: a set within
    :data:`CACHE_TOLERANCE` of one seen before (still bricks) reuses them.
    """
    prm = params or SplitParams()
    labels = np.full(len(points), -1, dtype=np.int64)
    pieces: dict[int, Piece] = {}
    nxt = 0
    groups: list[tuple[str, np.ndarray]] = []
    for color in sorted(set(color_names)):
        comps = [c for c, name in enumerate(color_names) if name == color]
        idx = np.flatnonzero(np.isin(components, comps))
        if len(idx) == 0:
            continue
        if prm.group_link <= 0:
            groups.append((color, idx))
            continue
        # Same-coloured blobs farther apart than ``group_link`` are split separately.
        link = radius_components(points[idx, :2], prm.group_link)
        groups += [(color, idx[link == g]) for g in range(int(link.max()) + 1)]
    for color, idx in groups:
        comps = np.unique(components[idx]).tolist()
        cpts = points[idx]
        if _fits_one_footprint(cpts[:, :2], cpts[:, 2], 2 * prm.top_rise):
            labels[idx] = nxt
            nxt += 1
            continue
        found = _cached(cache, color, cpts) if cache is not None else None
        if found is None:
            lo, hi = cpts[:, :2].min(0) - 0.07, cpts[:, :2].max(0) + 0.07
            others = np.ones(len(points), dtype=bool)
            others[idx] = False
            near = passthrough(table, lo, hi)
            found = split_cluster(cpts, 0.0, np.concatenate([points[others], table[near]]), prm)
            if cache is not None:
                cache.setdefault((color, len(cpts)), []).append((cpts.copy(), found))
        if not found:  # nothing fits (an odd shape): keep the colour clusters as they are
            for c in np.unique(fallback[idx]):
                if c >= 0:
                    labels[idx[fallback[idx] == c]] = nxt
                    nxt += 1
            continue
        for piece in found:
            labels[idx[piece.members]] = nxt
            if len(found) > 1:
                pieces[nxt] = piece
            nxt += 1
    return Segmentation(labels, pieces)
