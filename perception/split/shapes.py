"""The footprint model's vocabulary: known footprints, the splitter's tunables, rectangles.

A brick lying flat shows one of the known footprints (:data:`SHAPES`, from
:data:`~bt_clutter.domain.duplo.BRICK_SIZES`); the splitter places oriented
rectangles of those sizes (:class:`Rect`) and hands out :class:`Piece` s::

    r = Rect("2x2", np.array([0.5, 0.0]), 0.0, 0.0318, 0.0318, top_z=0.019, floor_z=0.017)
    inside_rect(xy, r), outside_distance(xy, r)   # (N,) bool, (N,) metres
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bt_clutter.domain.duplo import BRICK_SIZES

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
class Rect:
    size: str
    center: np.ndarray
    yaw: float
    length: float
    width: float
    top_z: float
    floor_z: float  # lowest point of its plateau
    group: int = -1  # the cover group (plateau or leftover points) that placed it


def rotate(xy: np.ndarray, yaw: float) -> np.ndarray:
    """World xy -> frame whose u axis points along ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([xy[:, 0] * c + xy[:, 1] * s, -xy[:, 0] * s + xy[:, 1] * c], axis=1)


def unrotate(uv: np.ndarray, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([uv[0] * c - uv[1] * s, uv[0] * s + uv[1] * c])


def inside_rect(xy: np.ndarray, r: Rect, grow: float = 0.0) -> np.ndarray:
    uv = rotate(xy - r.center, r.yaw)
    return (np.abs(uv[:, 0]) <= r.length / 2 + grow) & (np.abs(uv[:, 1]) <= r.width / 2 + grow)


def outside_distance(xy: np.ndarray, r: Rect) -> np.ndarray:
    uv = np.abs(rotate(xy - r.center, r.yaw))
    d = np.maximum(uv - np.array([r.length / 2, r.width / 2]), 0.0)
    return np.hypot(d[:, 0], d[:, 1])


def rect_grid(r: Rect, n: int = 7) -> np.ndarray:
    """``n`` x ``n`` sample points evenly inside a rectangle (world xy)."""
    g = (np.arange(n) + 0.5) / n - 0.5
    gu, gv = np.meshgrid(g * r.length, g * r.width)
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    return np.c_[r.center[0] + c * gu.ravel() - s * gv.ravel(),
                 r.center[1] + s * gu.ravel() + c * gv.ravel()]
