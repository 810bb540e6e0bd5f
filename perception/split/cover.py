"""Step 3 of the footprint model: greedy cover of a group of points by known footprints.

Every placement of every known footprint in a few candidate orientations is
scored at once on a raster (:class:`_Frame`): points newly explained, minus the
area left unseen, minus a little area; a placement that would hide lower points
or another object's top face is invalid. The best placement is refined by small
turns, kept, and the cover goes on until the group's points are explained::

    cover_group(plateau_points, everything, placed, SplitParams())   # appends to placed
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT
from bt_clutter.perception.bricks import wrap_half_pi
from bt_clutter.perception.split.raster import PAD, Raster, dilate, disk
from bt_clutter.perception.split.shapes import (
    SHAPES,
    Rect,
    SplitParams,
    inside_rect,
    outside_distance,
    rotate,
    unrotate,
)
from bt_clutter.perception.split.surfaces import blob_angles
from bt_clutter.perception.table import passthrough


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
        uv = rotate(xy, angle)
        origin = uv.min(0) - span
        n_u, n_v = (int(v) for v in np.ceil((uv.max(0) + span - origin) / cell) + 1)
        shape = (n_u, n_v)
        self.ras = Raster(angle, origin, shape, cell)
        seen_grid = self.ras.counts(seen) > 0
        seen_grid = dilate(seen_grid, disk(max(1, round(prm.seen_radius / cell))))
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

    def _taken(self, rects: Sequence[Rect], prm: SplitParams) -> np.ndarray:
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
                inside = inside_rect(block, r, -ras.cell).reshape(i1 - i0, j1 - j0)
                self._taken_mask[i0:i1, j0:j1] |= inside
            self._taken_ids = ids
            self._taken_int = ras.integral(self._taken_mask, self.pad)
        return self._taken_int

    def best(self, left: np.ndarray, side: np.ndarray, mine: Sequence[Rect], top_z: float,
             floor_z: float, prm: SplitParams,
             shapes: Sequence[tuple[str, float, float]] | None = None,
             ) -> tuple[float, Rect] | None:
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
        best: tuple[float, Rect] | None = None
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
            new = Raster.windows(new_int, pad, n, -g, di + 2 * g, dj + 2 * g, at)
            ok_new = new >= prm.min_points
            if not ok_new.any():
                continue
            if side_int is not None:
                new = new + Raster.windows(side_int, pad, n, -g, di + 2 * g, dj + 2 * g, at)
            contra = Raster.windows(self.contra, pad, n, k, di - 2 * k, dj - 2 * k, at)
            inner_area = float((di - 2) * (dj - 2))
            unseen = inner_area - Raster.windows(self.seen, pad, n, 1, di - 2, dj - 2, at)
            ok = (contra <= prm.max_contra) & (unseen <= prm.max_unseen * inner_area) & ok_new
            if taken_int is not None:
                ok &= Raster.windows(taken_int, pad, n, 0, di, dj, at) <= 0.1 * di * dj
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
            best = (float(gain.flat[b]), Rect(size, unrotate(np.array([cu, cv]), ras.yaw),
                                              wrap_half_pi(yaw), max(du, dv), min(du, dv),
                                              top_z, floor_z))
        return best


def _refine(best: tuple[float, Rect], lower: np.ndarray, seen: np.ndarray, left: np.ndarray,
            side: np.ndarray, mine: Sequence[Rect], top_z: float, floor_z: float,
            prm: SplitParams) -> tuple[float, Rect]:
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
                   placed: list[Rect], prm: SplitParams,
                   side: np.ndarray | None = None) -> list[Rect]:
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
    mine: list[Rect] = []
    # Pieces already placed at this height are solid: a new footprint may not overlap them.
    level = [r for r in placed if abs(r.top_z - top_z) < BRICK_HEIGHT / 2]
    while (~explained).sum() >= prm.min_points:
        left, left_side = xy[~explained], side_xy[~side_done]
        angles = blob_angles(left, prm)
        best: tuple[float, Rect] | None = None
        for a in angles:
            found = frame(a).best(left, left_side, level + mine, top_z, floor_z, prm)
            if found is not None and (best is None or found[0] > best[0]):
                best = found
        if best is None:
            break
        best = _refine(best, lower, seen, left, left_side, level + mine, top_z, floor_z, prm)
        mine.append(best[1])
        explained |= outside_distance(xy, best[1]) <= prm.absorb
        side_done |= outside_distance(side_xy, best[1]) <= prm.inside_tolerance
    placed.extend(mine)
    return mine


def explained(pts: np.ndarray, rects: Sequence[Rect], prm: SplitParams) -> np.ndarray:
    """Points within ``absorb`` of a rectangle, at a height its brick can have."""
    out = np.zeros(len(pts), dtype=bool)
    for r in rects:
        out |= ((outside_distance(pts[:, :2], r) <= prm.absorb)
                & (pts[:, 2] <= r.top_z + prm.top_rise)
                & (pts[:, 2] >= r.floor_z - BRICK_HEIGHT - prm.top_rise))
    return out


def cover_group(group: np.ndarray, everything: np.ndarray, placed: list[Rect],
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
        group = group[~explained(group, placed, prm)]
        if len(group) < prm.min_points:
            return
    side = None
    if cluster is not None:
        z = cluster[:, 2]
        side = cluster[(z < floor_z - prm.top_rise) & (z > floor_z - BRICK_HEIGHT - prm.top_rise)
                       & (z <= top_z)]
        if placed and len(side):
            side = side[~explained(side, placed, prm)]
    first = len(placed)
    _cover_plateau(group, lower, seen, placed, prm, side)
    placed[first:] = [replace(r, group=group_id) for r in placed[first:]]
