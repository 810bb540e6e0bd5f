"""Step 4 of the footprint model: the fewest footprints that explain a cluster.

The greedy cover explains a half-hidden 2x4 by its smallest visible parts;
:func:`merge` joins two pieces one 2x4 holds, :func:`exchange` gives a 2x4's
visible end back from a neighbour whose footprint took it (both place the
rectangles with :func:`perception.fit.fit_rect`)::

    rects = merge(points, rects, everything, tops, SplitParams())
    rects = exchange(points, rects, everything, tops, SplitParams())
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES
from bt_clutter.perception.bricks import min_area_rect_yaw
from bt_clutter.perception.fit import fit_rect
from bt_clutter.perception.split.members import owners
from bt_clutter.perception.split.shapes import (
    SHAPES,
    Rect,
    SplitParams,
    inside_rect,
    outside_distance,
    rect_grid,
)
from bt_clutter.perception.table import passthrough


def merge(pts: np.ndarray, rects: list[Rect], everything: np.ndarray, tops: np.ndarray,
           prm: SplitParams) -> list[Rect]:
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
        owner = owners(pts, rects, prm)
        found: tuple[float, int, int, Rect] | None = None
        for i in range(len(rects)):
            for j in range(i + 1, len(rects)):
                a, b = rects[i], rects[j]
                if (a.size == b.size == "2x4" or a.group == b.group
                        or abs(a.top_z - b.top_z) > BRICK_HEIGHT / 2
                        or float(np.hypot(*(a.center - b.center))) > length + prm.absorb):
                    continue
                mine = ((owner == i) & (outside_distance(pts[:, :2], a) <= prm.absorb)
                        | (owner == j) & (outside_distance(pts[:, :2], b) <= prm.absorb))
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
                merged = Rect("2x4", fit.center, fit.yaw, length, width, top, floor)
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


def _crowds(r: Rect, others: Sequence[Rect]) -> bool:
    """Whether ``r`` fills much of a place a brick of its layer among ``others`` holds."""
    grid = rect_grid(r)
    return any(abs(o.top_z - r.top_z) < BRICK_HEIGHT / 2
               and inside_rect(grid, o).mean() > MAX_MERGE_OVERLAP for o in others)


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


def _misfits(pts: np.ndarray, rects: Sequence[Rect], prm: SplitParams) -> int:
    """Points lying more than ``misfit`` outside the footprint that owns them: a footprint
    turned or shifted off its brick leaves its brick's corners out."""
    owner = owners(pts, rects, prm)
    out = 0
    for k, r in enumerate(rects):
        out += int((outside_distance(pts[owner == k, :2], r) > prm.misfit).sum())
    return out


def exchange(pts: np.ndarray, rects: list[Rect], everything: np.ndarray, tops: np.ndarray,
              prm: SplitParams) -> list[Rect]:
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
        owner = owners(pts, rects, prm)
        best: tuple[int, list[Rect]] | None = None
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

    def level_tops(self, r: Rect, prm: SplitParams) -> np.ndarray:
        """Its own top faces at ``r``'s level (side faces of bricks on it would pull a
        fit off)."""
        z = self.pts[:, 2]
        return self.own_top & (z <= r.top_z + prm.top_rise) & (z >= r.floor_z - prm.link_dz)


def _extension_trials(ev: _Evidence, rects: list[Rect], owner: np.ndarray,
                      prm: SplitParams) -> Iterator[list[Rect]]:
    length, width = BRICK_SIZES["2x4"][0], BRICK_SIZES["2x4"][1]
    xy = ev.xy
    for q, rq in enumerate(rects):
        if rq.size != "2x2":
            continue
        level = ev.level_tops(rq, prm)
        for turn in (0.0, math.pi / 2, math.pi, 1.5 * math.pi):
            d = np.array([math.cos(rq.yaw + turn), math.sin(rq.yaw + turn)])
            ext = Rect("2x4", rq.center + d * (length - width) / 2, rq.yaw + turn,
                        length, width, rq.top_z, rq.floor_z)
            take = level & (outside_distance(xy, ext) <= prm.inside_tolerance)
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
            new = Rect("2x4", fit.center, fit.yaw, length, width, rq.top_z, rq.floor_z)
            trial = [new]
            losers = set(owner[take].tolist())
            for k, r in enumerate(rects):
                if k == q:
                    continue
                if k in losers and abs(r.top_z - rq.top_z) < BRICK_HEIGHT / 2:
                    rest = ((owner == k) & ev.own_top
                            & ~(outside_distance(xy, new) <= prm.inside_tolerance))
                    refit = _refit(xy[rest], r, ev, prm)
                    if refit is None:
                        continue  # nothing of it is left: the 2x4 explains it
                    r = refit
                trial.append(r)
            if not _crowds(new, trial[1:]):
                yield trial


def _refit(xy: np.ndarray, r: Rect, ev: _Evidence, prm: SplitParams) -> Rect | None:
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
            return Rect(size, fit.center, fit.yaw, length, width, r.top_z, r.floor_z)
    return r
