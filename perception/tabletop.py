"""The tabletop perception pipeline (thesis 2.5.1, Fig. 2.8): frame -> TableBelief.

    frame --unproject--> cloud --pass-through--> table volume --RANSAC--> table plane
          --> object points --Euclidean clustering--> regions
          --> colour-aware clustering--> bricks --neighbours, height--> region states

Only the camera frame enters; nothing of the simulator's ground truth does::

    belief = perceive(world.observe())
    [r.state for r in belief.regions]

Registered as perception pipeline ``tabletop``; every tunable is a parameter
(see :data:`PARAMS`), filled once: by the loader for a tree's ``observe`` node, by
:func:`tabletop_params` for a direct caller. :func:`run_pipeline` does the work and
can record the milliseconds of each stage for :func:`perception.evaluate.benchmark`.

A camera with depth noise (:mod:`bt_clutter.sim.depth_noise`, a real Kinect) scatters
the table's points a few millimetres about its plane and smears object edges onto the
table (a pixel of table reads a brick's depth). Two rules keep those out of the objects,
both measured from the frame and no-ops on perfect depth: objects start
``noise_margin`` standard deviations of the table's own measured noise above it (not
less than ``object_margin``), and points of the table's colour (measured on the plane's
inliers) nearer it than any brick colour are table, whatever their depth. Brick tops
are then the robust height of their top faces, not their highest point.

A brick's size is a claim only when the camera saw its footprint's top face
(``size_fill``, :func:`perception.bricks.size_known`): a brick partly hidden under
others keeps the footprint model's best guess as ``size`` with ``size_known=False``.
On dense piles a quarter of such guesses are wrong, with or without depth noise. Two
same-coloured 2x2s side by side fill a 2x4's footprint; the colour image, which depth
noise leaves alone, sees the gap between them (:mod:`perception.seams`): a 2x4 seen
whole with a seam across its middle becomes two 2x2s (``seam_split``), and a 2x4 whose
interior shows anything but its top face claims no size (``max_breaks``).

One table: every height comes from the fitted plane (``table_z``, the plane at the
scene centre, and each point's height above the plane), never from the a-priori
table height; the a-priori layout only places the pass-through box.

Randomness: the plane RANSAC draws from ``rng`` (the ``observe`` node passes the
run's ``perception`` stream, :mod:`bt_clutter.seeds`), unless the ``seed``
parameter pins it: then every call draws from a fresh ``default_rng(seed)``, as
every call did with seed 0 before the run's streams existed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.beliefs.table import Brick, Region, TableBelief
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES, COLORS
from bt_clutter.domain.tabletop import SCENE_CENTER_XY, TABLE_VOLUME_HI, TABLE_VOLUME_LO
from bt_clutter.params import Param
from bt_clutter.perception.bricks import (
    SIZE_FILL,
    TOP_BAND,
    BrickMeasure,
    attach_fragments,
    chromaticity,
    color_components,
    footprint_fill,
    measure_brick,
    neighbour_counts,
    size_known,
)
from bt_clutter.perception.cloud import frame_to_points
from bt_clutter.perception.palette import nearest_color
from bt_clutter.perception.pipeline_params import check_filled, filled
from bt_clutter.perception.regions import regions_by_gap
from bt_clutter.perception.seams import has_seam, interior_breaks, top_face_breaks
from bt_clutter.perception.split import Piece, SplitParams, segment_region, top_face_mask
from bt_clutter.perception.states import PILE_HEIGHT, region_state
from bt_clutter.perception.support import Footprint, support_upgrades
from bt_clutter.perception.table import (
    NOISELESS,
    fit_table_plane,
    height_above,
    passthrough,
    plane_noise,
    plane_random,
    plane_z_at,
)
from bt_clutter.perception.tracking import match_ids
from bt_clutter.registry import register_perception

# A 2x4 top face seen whole shows at most this many other pixels in its interior
# (experiment perception, seeds 0-2 with Kinect noise: 117 of the 119 lone 2x4s whose
# size was claimed show none or one; a piled 2x4's footprint may sit 4 mm off its brick).
MAX_BREAKS = 1

ROI_MIN = list(TABLE_VOLUME_LO)
ROI_MAX = list(TABLE_VOLUME_HI)

PARAMS: dict[str, Param] = {
    "roi_min": Param(list, ROI_MIN, "pass-through box, low corner [x, y, z] (the table volume)"),
    "roi_max": Param(list, ROI_MAX, "pass-through box, high corner [x, y, z]"),
    "plane_threshold": Param(float, 0.003, "RANSAC inlier distance to the table plane, m"),
    "plane_iterations": Param(int, 100, "RANSAC iterations"),
    "seed": Param(int, None, "pins the plane RANSAC: every observation draws from a fresh "
                             "default_rng(seed) (unset: from the run's perception stream; "
                             "0 is how every observation drew before the streams)"),
    "plane_solver": Param(str, "numpy", "RANSAC implementation", choices=("numpy", "open3d")),
    "object_margin": Param(float, 0.004, "object points lie this far above the table plane, m"),
    "noise_margin": Param(float, 3.0, "and at least this many standard deviations of the "
                                      "table's measured depth noise above it (0: off)"),
    "drop_table_colored": Param(bool, True, "points nearer the table's colour than any brick "
                                            "colour are table (a noisy camera's smeared edges)"),
    "region_gap": Param(float, 0.02, "minimum distance between points of different regions, m"),
    "link_radius": Param(float, 0.006, "point spacing that links a surface (a few pixels), m"),
    "min_region_points": Param(int, 10, "smaller regions are noise"),
    "brick_radius": Param(float, 0.006, "spatial link radius of colour-aware clustering, m"),
    "color_weight": Param(float, 0.1, "metres per unit of chromaticity difference"),
    "brick_z_scale": Param(float, 0.5, "height scale in that metric (side faces sample sparsely)"),
    "min_brick_points": Param(int, 20, "smaller colour clusters are fragments, not bricks"),
    "fragment_attach": Param(float, 0.02, "a fragment joins a same-coloured brick this close, m"),
    "neighbour_gap": Param(float, 0.01, "bricks closer than this are neighbours (clutter), m"),
    "pile_height": Param(float, PILE_HEIGHT, "a region higher than this above the table is piled"),
    "size_tolerance": Param(float, 0.01, "footprint slack before a brick counts as merged, m"),
    "split_bricks": Param(bool, True, "split same-coloured bricks in contact with the known "
                                      "footprints (perception.split)"),
    "track": Param(bool, True, "keep brick ids across observations (perception.tracking)"),
    "support_rule": Param(bool, True, "a half-hidden 2x2 holding up a piled brick is a 2x4 "
                                      "(perception.support)"),
    "seam_split": Param(bool, True, "a 2x4 seen whole with a seam across its middle in the "
                                    "colour image is two same-coloured 2x2s (perception.seams)"),
    "max_breaks": Param(int, MAX_BREAKS, "a 2x4's size is known only when its footprint's "
                                         "interior shows at most this many pixels of something "
                                         "other than its top face (perception.seams)",
                        minimum=0),
    "size_fill": Param(float, SIZE_FILL, "a brick's size is known (size_known) when its points "
                                         "show this share of its footprint's top face (0: "
                                         "every size is known)", minimum=0.0, maximum=1.0),
}

OWNER = "tabletop perception"


def tabletop_params(**overrides: Any) -> dict[str, Any]:
    """Every parameter of the pipeline: :data:`PARAMS`' defaults with ``overrides``
    (checked), as the loader fills an ``observe`` node's."""
    return filled(PARAMS, overrides, OWNER)


class _Stages:
    """Accumulates wall-clock milliseconds per pipeline stage (when asked)."""

    def __init__(self, timings: dict[str, float] | None) -> None:
        self.timings = timings
        self._t = time.perf_counter()

    def mark(self, stage: str) -> None:
        if self.timings is None:
            return
        now = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + (now - self._t) * 1000.0
        self._t = now


def table_colored(colors: np.ndarray, table_colors: np.ndarray) -> np.ndarray:
    """(N,) bool: ``colors`` (N, 3) whose chromaticity is nearer the table's (the median
    of ``table_colors``, the plane's inliers) than every brick colour's."""
    if len(table_colors) == 0:
        return np.zeros(len(colors), dtype=bool)
    chroma = chromaticity(colors)
    table = np.median(chromaticity(table_colors), axis=0)
    palette = chromaticity(np.array(list(COLORS.values()), dtype=float))
    to_table = np.sum((chroma - table) ** 2, axis=1)
    to_brick = np.min(np.sum((chroma[:, None, :] - palette[None]) ** 2, axis=2), axis=1)
    return to_table < to_brick


def _empty(frame: CameraFrame, table_z: float) -> TableBelief:
    return TableBelief(stamp=frame.stamp, table_z=table_z)


def with_piece(m: BrickMeasure, piece: Piece) -> BrickMeasure:
    """A brick's measure with the footprint model's pose and size (its points may show
    only part of it)."""
    centroid = np.array([piece.center[0], piece.center[1], m.centroid[2]])
    extent = np.array([piece.length, piece.width, m.extent[2]])
    return replace(m, centroid=centroid, yaw=piece.yaw, extent=extent, size=piece.size)


def _split(points: np.ndarray, colors: np.ndarray, components: np.ndarray, labels: np.ndarray,
           table: np.ndarray, cache: dict[Any, Any] | None,
           ) -> tuple[np.ndarray, dict[int, Piece]]:
    """Brick labels of a region after the footprint model (perception.split), from its
    colour components however small (``components``) and the colour clustering's bricks
    (``labels``, kept for a colour nothing fits)."""
    n = int(components.max()) + 1 if len(components) else 0
    names = [nearest_color(colors[components == c].mean(axis=0)) for c in range(n)]
    seg = segment_region(points, colors, components, names, labels, table, cache=cache)
    return seg.labels, seg.pieces


def _apply_support(bricks: list[Brick], first: int, region_points: np.ndarray,
                   table: np.ndarray, table_z: float) -> None:
    """Half-hidden 2x2s a piled brick rests on become 2x4s (perception.support); heights
    count from the fitted table plane (``table_z``)."""
    mine = bricks[first:]
    feet = [Footprint(np.asarray(b.centroid, float)[:2], float(b.yaw), float(b.extent[0]),
                      float(b.extent[1]), float(b.top_z), b.size) for b in mine]
    if not any(f.top > table_z + 1.5 * BRICK_HEIGHT for f in feet):
        return  # nothing piled
    lo, hi = region_points[:, :2].min(0) - 0.07, region_points[:, :2].max(0) + 0.07
    near = table[np.all((table[:, :2] >= lo) & (table[:, :2] <= hi), axis=1)]
    around = np.concatenate([region_points, near])
    # Only upward faces show that a place is free: the oblique camera sees the side
    # faces of lower bricks under an overhanging one.
    around = around[top_face_mask(around, np.zeros((0, 3)), SplitParams())]
    for k, f in support_upgrades(feet, around, table_z).items():
        b = mine[k]
        bricks[first + k] = replace(
            b, size=f.size, yaw=f.yaw,
            centroid=np.array([f.center[0], f.center[1], b.centroid[2]]),
            extent=np.array([f.length, f.width, b.extent[2]]))


def _top_breaks(frame: CameraFrame, m: BrickMeasure, points: np.ndarray, colors: np.ndarray,
                noise: float) -> np.ndarray:
    """perception.seams.top_face_breaks of a measured brick (its top colour: the median of
    its top-face points')."""
    top = points[:, 2] > m.top_z - max(TOP_BAND, 3.0 * noise)
    rgb = np.median(colors[top] if top.any() else colors, axis=0)
    return top_face_breaks(frame, np.asarray(m.centroid, float)[:2], float(m.yaw),
                           float(m.extent[0]), float(m.extent[1]), float(m.top_z), rgb, noise)


def _split_seams(frame: CameraFrame, points: np.ndarray, colors: np.ndarray,
                 labels: np.ndarray, pieces: dict[int, Piece], table_z: float, noise: float,
                 threshold: float) -> tuple[np.ndarray, dict[int, Piece]]:
    """Brick labels with every 2x4 whose top face the camera saw whole (``threshold``,
    size_known) and whose colour image shows a seam across its middle split into two
    2x2s (perception.seams): two same-coloured 2x2s side by side."""
    labels, pieces = labels.copy(), dict(pieces)
    n = int(labels.max()) + 1 if len(labels) else 0
    side = BRICK_SIZES["2x2"][0]
    halves: list[int] = []
    for i in range(n):
        idx = np.flatnonzero(labels == i)
        m = measure_brick(points[idx], colors[idx], table_z, noise)
        if i in pieces:
            m = with_piece(m, pieces[i])
        if m.size != "2x4":
            continue
        center = np.asarray(m.centroid, float)[:2]
        length, width = float(m.extent[0]), float(m.extent[1])
        fill = footprint_fill(points[idx], m.top_z, center, m.yaw, length, width, noise)
        if not size_known(fill, threshold):
            continue
        if not has_seam(_top_breaks(frame, m, points[idx], colors[idx], noise), width):
            continue
        axis = np.array([math.cos(m.yaw), math.sin(m.yaw)])
        far = (points[idx, :2] - center) @ axis > 0.0
        labels[idx[far]] = n
        for label, sign, members in ((i, -1.0, idx[~far]), (n, 1.0, idx[far])):
            pieces[label] = Piece("2x2", center + sign * axis * side / 2, float(m.yaw), side,
                                  side, float(m.top_z), members)
        halves += [i, n]
        n += 1
    return _repair_halves(frame, points, colors, labels, pieces, halves, table_z, noise,
                          threshold)


def _repair_halves(frame: CameraFrame, points: np.ndarray, colors: np.ndarray,
                   labels: np.ndarray, pieces: dict[int, Piece], halves: list[int],
                   table_z: float, noise: float, threshold: float
                   ) -> tuple[np.ndarray, dict[int, Piece]]:
    """Seam-split halves re-paired: the footprint model may cover three same-coloured
    2x2 cells (a 2x2 beside a 2x4) with a 2x4 across the seam and a 2x2 over the 2x4's
    far half. The seam splits the wrong 2x4; the half beside the lone 2x2 and that 2x2
    are the real 2x4 when together they measure one, seen whole with no seam across."""
    labels, pieces = labels.copy(), dict(pieces)
    length4, width4 = BRICK_SIZES["2x4"][0], BRICK_SIZES["2x4"][1]
    used: set[int] = set()
    twin = {h: halves[k ^ 1] for k, h in enumerate(halves)}
    for h in halves:
        if h in used:
            continue
        mine = np.flatnonzero(labels == h)
        color = measure_brick(points[mine], colors[mine], table_z, noise).color
        center_h = np.asarray(pieces[h].center, float)
        for j in (int(x) for x in np.unique(labels[labels >= 0])):
            if j in (h, twin[h]) or j in used:
                continue
            theirs = np.flatnonzero(labels == j)
            mj = measure_brick(points[theirs], colors[theirs], table_z, noise)
            if j in pieces:
                mj = with_piece(mj, pieces[j])
            if mj.size != "2x2" or mj.color != color:
                continue
            if np.linalg.norm(np.asarray(mj.centroid, float)[:2] - center_h) > 1.3 * width4:
                continue
            union = np.concatenate([mine, theirs])
            m = measure_brick(points[union], colors[union], table_z, noise)
            if not (0.85 * length4 <= m.extent[0] <= 1.15 * length4
                    and m.extent[1] <= 1.2 * width4):
                continue
            center = np.asarray(m.centroid, float)[:2]
            fill = footprint_fill(points[union], m.top_z, center, m.yaw, length4, width4, noise)
            m = replace(m, extent=np.array([length4, width4, m.extent[2]]), size="2x4")
            if not size_known(fill, threshold) or has_seam(
                    _top_breaks(frame, m, points[union], colors[union], noise), width4):
                continue
            labels[theirs] = h
            pieces[h] = Piece("2x4", center, float(m.yaw), length4, width4, float(m.top_z),
                              union)
            pieces.pop(j, None)
            used |= {h, j}
            break
    return _relabel(labels, pieces)


def _relabel(labels: np.ndarray, pieces: dict[int, Piece]) -> tuple[np.ndarray, dict[int, Piece]]:
    """Labels renumbered 0..k-1 in order (a merge leaves a hole), pieces with them."""
    present = [int(x) for x in np.unique(labels[labels >= 0])]
    new_of = {old: k for k, old in enumerate(present)}
    out = labels.copy()
    for old, k in new_of.items():
        out[labels == old] = k
    return out, {new_of[i]: pc for i, pc in pieces.items() if i in new_of}


def _mark_size_known(frame: CameraFrame, bricks: list[Brick], first: int, threshold: float,
                     max_breaks: int, noise: float) -> None:
    """Each brick of ``bricks[first:]`` whose final footprint its points show less than
    ``threshold`` of gets ``size_known=False`` (perception.bricks.size_known), and so
    does a 2x4 whose footprint's interior shows more than ``max_breaks`` pixels of
    something other than its top face (perception.seams: two bricks, or the footprint
    off its brick)."""
    if threshold <= 0.0:
        return  # every call trusted
    for k in range(first, len(bricks)):
        b = bricks[k]
        # At least the size class's footprint: a sliver measured as is fills its own.
        length = max(float(b.extent[0]), BRICK_SIZES[b.size][0])
        width = max(float(b.extent[1]), BRICK_SIZES[b.size][1])
        fill = footprint_fill(b.points, b.top_z, np.asarray(b.centroid, float)[:2], float(b.yaw),
                              length, width, noise)
        known = size_known(fill, threshold)
        if known and b.size == "2x4":
            m = BrickMeasure(np.asarray(b.centroid, float), float(b.yaw),
                             np.asarray(b.extent, float), float(b.top_z), b.color, b.size,
                             b.bbox_min, b.bbox_max)
            breaks = _top_breaks(frame, m, b.points, b.colors, noise)
            known = interior_breaks(breaks, float(b.extent[0]), float(b.extent[1])) <= max_breaks
        if not known:
            bricks[k] = replace(b, size_known=False)


def run_pipeline(
    frame: CameraFrame,
    params: Mapping[str, Any],
    timings: dict[str, float] | None = None,
    cache: dict[Any, Any] | None = None,
    *,
    rng: np.random.Generator | None = None,
) -> TableBelief:
    """Frame -> belief. ``params``: every parameter (:func:`tabletop_params`);
    ``rng``: what the plane RANSAC draws from unless ``params["seed"]`` pins it;
    ``timings`` (if given) receives milliseconds per stage; ``cache`` keeps footprint
    splits between calls (see :func:`perception.split.segment_region`)."""
    check_filled(PARAMS, params, OWNER)
    prm = params
    random = plane_random(prm["seed"], rng)
    st = _Stages(timings)

    points, colors = frame_to_points(frame)
    st.mark("cloud")

    keep = passthrough(points, prm["roi_min"], prm["roi_max"])
    points, colors = points[keep], colors[keep]
    st.mark("passthrough")
    if len(points) < 3:  # no table in view: no plane, no height
        return _empty(frame, math.nan)

    plane, inliers = fit_table_plane(
        points,
        distance_threshold=prm["plane_threshold"],
        iterations=prm["plane_iterations"],
        rng=random,
        solver=prm["plane_solver"],
    )
    table_z = plane_z_at(plane, *SCENE_CENTER_XY)
    table_points = points[inliers]
    # Objects: above the plane and over the table's extent (the inliers' footprint).
    lo_xy = points[inliers, :2].min(axis=0)
    hi_xy = points[inliers, :2].max(axis=0)
    over = np.all((points[:, :2] >= lo_xy) & (points[:, :2] <= hi_xy), axis=1)
    sigma = plane_noise(points, plane)  # about 1e-6 m on perfect depth
    noise = sigma if sigma > NOISELESS else 0.0
    margin = prm["object_margin"]
    if prm["noise_margin"] > 0:
        margin = max(margin, prm["noise_margin"] * sigma)
    obj = over & (height_above(points, plane) > margin)
    if prm["drop_table_colored"] and obj.any():
        obj[obj] = ~table_colored(colors[obj], colors[inliers])
    points, colors = points[obj], colors[obj]
    st.mark("plane")
    if len(points) == 0:
        return _empty(frame, table_z)

    region_of = regions_by_gap(
        points,
        gap=prm["region_gap"],
        link=prm["link_radius"],
        min_points=prm["min_region_points"],
        z_scale=prm["brick_z_scale"],
    )
    st.mark("regions")

    heights = height_above(points, plane)
    bricks: list[Brick] = []
    regions: list[Region] = []
    n_regions = int(region_of.max()) + 1 if len(region_of) else 0
    for r in range(n_regions):
        idx = np.flatnonzero(region_of == r)
        rp, rc = points[idx], colors[idx]
        # Colour components once: the bricks attach their fragments, the footprint
        # splitter reads the components as they are.
        features, components = color_components(
            rp, rc, radius=prm["brick_radius"], color_weight=prm["color_weight"],
            z_scale=prm["brick_z_scale"])
        labels = attach_fragments(features, components, min_points=prm["min_brick_points"],
                                  attach_radius=prm["fragment_attach"])
        pieces: dict[int, Piece] = {}
        if prm["split_bricks"]:
            labels, pieces = _split(rp, rc, components, labels, table_points, cache)
        if prm["seam_split"]:
            labels, pieces = _split_seams(frame, rp, rc, labels, pieces, table_z, noise,
                                          prm["size_fill"])
        k = int(labels.max()) + 1 if len(labels) else 0
        if k == 0:
            continue  # only fragments: not a graspable object
        clouds = [rp[labels == i] for i in range(k)]
        counts = neighbour_counts(clouds, prm["neighbour_gap"])
        region_id = len(regions)
        ids = []
        footprints = []
        for i, cloud in enumerate(clouds):
            m = measure_brick(cloud, rc[labels == i], table_z, noise)
            if i in pieces:  # a brick the footprint model found: its pose and size class
                m = with_piece(m, pieces[i])
            brick = Brick(
                id=len(bricks),
                region=region_id,
                points=cloud,
                colors=rc[labels == i],
                centroid=m.centroid,
                yaw=m.yaw,
                extent=m.extent,
                top_z=m.top_z,
                color=m.color,
                size=m.size,
                neighbours=int(counts[i]),
                bbox_min=m.bbox_min,
                bbox_max=m.bbox_max,
            )
            bricks.append(brick)
            ids.append(brick.id)
            footprints.append((m.extent[0], m.extent[1]))
        if prm["support_rule"]:
            _apply_support(bricks, len(bricks) - len(ids), rp, table_points, table_z)
        _mark_size_known(frame, bricks, len(bricks) - len(ids), prm["size_fill"],
                         prm["max_breaks"], noise)
        state = region_state(
            float(heights[idx].max()),
            counts.tolist(),
            footprints,
            pile_height=prm["pile_height"],
            size_tolerance=prm["size_tolerance"],
        )
        regions.append(
            Region(
                id=region_id,
                state=state,
                brick_ids=ids,
                bbox_min=rp.min(axis=0),
                bbox_max=rp.max(axis=0),
                points=rp,
            )
        )
    st.mark("bricks_states")
    kept = region_of >= 0
    return TableBelief(
        stamp=frame.stamp, table_z=table_z, bricks=bricks, regions=regions, cloud=points[kept],
        next_id=len(bricks),
    )


def _as_frame(observation: Any) -> CameraFrame:
    """The head-camera frame of an observation: a CameraFrame, or something holding one."""
    if isinstance(observation, CameraFrame):
        return observation
    for key in ("frame", "head", "camera"):
        value = getattr(observation, key, None)
        if value is None and isinstance(observation, Mapping):
            value = observation.get(key)
        if isinstance(value, CameraFrame):
            return value
    raise TypeError(
        f"tabletop perception needs a CameraFrame (or an observation with .frame), "
        f"got {type(observation).__name__}"
    )


@register_perception("tabletop", params=PARAMS, worlds=("tabletop",))
def perceive(
    frame: CameraFrame | Any, previous: TableBelief | None = None, *,
    rng: np.random.Generator | None = None, **params: Any
) -> TableBelief:
    """Tabletop belief from one head-camera frame: table plane, regions with states, bricks.

    ``frame`` is a :class:`CameraFrame` or an observation carrying one (as
    ``.frame``/``["frame"]``). ``params``: every parameter, filled (the loader fills
    an ``observe`` node's; :func:`tabletop_params` a direct caller's). With
    ``previous`` (the last belief), brick ids follow the bricks (``track``) and
    footprint splits of unchanged point sets are reused.
    """
    cache = previous.split_cache if previous is not None else {}
    if len(cache) > CACHE_LIMIT:
        cache = {}
    belief = run_pipeline(_as_frame(frame), params, cache=cache, rng=rng)
    belief.split_cache = cache
    if params["track"] and previous is not None:
        belief = track(previous, belief)
    return belief


# Footprint splits remembered between observations (colour point sets of still bricks).
CACHE_LIMIT = 512


def track(previous: TableBelief, belief: TableBelief) -> TableBelief:
    """``belief`` with brick ids that follow ``previous``'s (perception.tracking)."""
    matching = match_ids(previous.bricks, belief.bricks, previous.next_id)
    new_id = {b.id: i for b, i in zip(belief.bricks, matching.ids, strict=True)}
    bricks = [replace(b, id=new_id[b.id]) for b in belief.bricks]
    regions = [replace(r, brick_ids=[new_id[i] for i in r.brick_ids]) for r in belief.regions]
    return replace(belief, bricks=bricks, regions=regions, next_id=matching.next_id)
