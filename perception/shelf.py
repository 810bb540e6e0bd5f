"""The shelf perception pipeline (thesis 3.4.1, perception a-d and planning a): frame -> ShelfBelief.

    frame --unproject--> cloud --pass-through--> shelf volume --RANSAC--> support plane
          (its extent: the planning bounding box) --> object points --downsample-->
          --spatial clustering, split by colour--> clusters --split by gaps across, height
          steps and size (same-coloured neighbours)--> object clusters --> boxes (extra depth,
          occluded ones extended down to the support) --> target by colour and size
          (or, in the projector's shadow, by colour and the support plane alone)
          --> voxel belief (free / occupied / hidden, kept across moves)

Only the camera frame enters, plus what is known a priori: the shelf's
approximate place (:data:`bt_clutter.domain.shelf.SHELF`) and the target's
size and colour (:data:`~bt_clutter.domain.shelf.TARGET`)::

    belief = perceive(world.observe())                 # first observation
    belief = perceive(world.observe(), belief)         # keeps the voxel knowledge
    belief.target, [o.occluded for o in belief.objects], belief.voxels.counts()

Registered as perception pipeline ``shelf``; every tunable is a parameter
(:data:`PARAMS`), filled once (by the loader, or :func:`shelf_params`); the support
plane's RANSAC draws from the run's ``perception`` stream unless the ``seed``
parameter pins it (as in :mod:`perception.tabletop`). The planning box (and so the voxel grid) is fixed by the
first observation and kept after, so the knowledge of every voxel carries
over from one observation to the next.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.beliefs.shelf import TARGET_ID, ObjectBox, ShelfBelief, VoxelBelief, VoxelGrid
from bt_clutter.domain.shelf import SHELF, TARGET
from bt_clutter.params import Param
from bt_clutter.perception.bricks import chromaticity, color_clusters
from bt_clutter.perception.pipeline_params import check_filled, filled
from bt_clutter.perception.shelf_shadow import target_in_shadow
from bt_clutter.perception.shelf_split import SplitParams, split_labels
from bt_clutter.perception.table import (
    NOISELESS,
    fit_table_plane,
    height_above,
    passthrough,
    plane_noise,
    plane_random,
    point_bounds,
)
from bt_clutter.perception.voxels import camera_eye, linear_depth, update_voxels
from bt_clutter.registry import register_perception

_WALL = 0.008  # keep this far inside the walls: their faces are not objects
# From just inside the support's front edge: the cabinet's front face below it is no support.
ROI_MIN = [SHELF.front_x + 0.002, SHELF.center_y - SHELF.half_width + _WALL, SHELF.support_z - 0.03]
ROI_MAX = [SHELF.back_x - _WALL, SHELF.center_y + SHELF.half_width - _WALL, SHELF.top_z - 0.02]
TARGET_CHROMA = [float(v) for v in chromaticity(np.array([TARGET.rgb]))[0]]

PARAMS: dict[str, Param] = {
    "roi_min": Param(list, ROI_MIN, "pass-through box, low corner [x, y, z] (the shelf volume)"),
    "roi_max": Param(list, ROI_MAX, "pass-through box, high corner [x, y, z]"),
    "support_z": Param(float, SHELF.support_z, "approximate height of the support board, m"),
    "support_band": Param(float, 0.03, "RANSAC looks for the support this close to support_z, m"),
    "plane_threshold": Param(float, 0.003, "RANSAC inlier distance to the support plane, m"),
    "plane_iterations": Param(int, 100, "RANSAC iterations"),
    "seed": Param(int, None, "pins the plane RANSAC: every observation draws from a fresh "
                             "default_rng(seed) (unset: from the run's perception stream; "
                             "0 is how every observation drew before the streams)"),
    "object_margin": Param(float, 0.004, "object points lie this far above the support, m"),
    "min_object_height": Param(float, 0.02, "a cluster whose top is lower above the support "
                               "is the support's own depth noise, not an object (every object "
                               "shows its top; the shortest catalogue kind is 10 cm tall), m"),
    "downsample": Param(float, 0.005, "voxel size of the downsampled object cloud, m"),
    "cluster_gap": Param(float, 0.012, "points closer than this (in the linking metric) are one object"),
    "depth_scale": Param(float, 0.5, "x is scaled by this when linking points (sparse top faces)"),
    "min_cluster_points": Param(int, 10, "smaller clusters (downsampled) join a neighbour or are noise"),
    "color_weight": Param(float, 0.1, "metres per unit of chromaticity difference"),
    "fragment_gap": Param(float, 0.02, "clusters of one colour this close are one object, m"),
    "fragment_chroma": Param(float, 0.05, "chromaticity difference still taken as one colour"),
    "sliver_points": Param(int, 20, "a cluster of fewer (downsampled) points joins one of its "
                           "colour whose footprint nearly touches its own, at any height"),
    "split_gap": Param(float, 0.005, "an empty strip across the view this wide between points "
                       "of one colour separates two objects, m"),
    "split_step": Param(float, 0.006, "depth slices of one colour whose tops differ by more "
                        "are two objects (one standing behind the other), m"),
    "max_object_length": Param(float, 0.135, "a cluster longer than this in x or y is two "
                               "objects (the largest catalogue object is 0.12 m), m"),
    "depth_threshold": Param(float, 0.045, "a cluster shallower than this (x) gets extra depth, m"),
    "assumed_depth": Param(float, 0.065, "depth given to a shallow cluster's box, m"),
    "touch_tolerance": Param(float, 0.012, "a cluster this close to the support touches it, m"),
    "target_chroma": Param(list, TARGET_CHROMA, "the target's chromaticity (r, g, b) / sum"),
    "target_chroma_tolerance": Param(float, 0.12, "colour distance still taken for the target"),
    "target_size": Param(list, list(TARGET.size), "the target's size x, y, height, m"),
    "target_size_tolerance": Param(float, 0.015, "a target-coloured cluster wider than the "
                                   "target by this, or whose top is this much higher or lower "
                                   "than the target's, is not the target (a decoy), m"),
    "min_target_pixels": Param(int, 30, "target-coloured pixels needed to see the target"),
    "remember_target": Param(bool, True, "keep the target where an earlier frame saw it while "
                             "this one shows neither it nor empty space there, nor another "
                             "object (belief.target_remembered)"),
    "shadow_target": Param(bool, True, "see the target where only the colour image shows it "
                           "(the depth camera's projector shadow), when its pixels show where "
                           "it stands and its height (perception.shelf_shadow)"),
    "voxel_size": Param(float, 0.01, "edge of the belief's voxels, m"),
    "grid_height": Param(float, 0.12, "the voxel grid covers this much above the support, m"),
}

OWNER = "shelf perception"


def shelf_params(**overrides: Any) -> dict[str, Any]:
    """Every parameter of the pipeline: :data:`PARAMS`' defaults with ``overrides``
    (checked), as the loader fills an ``observe`` node's."""
    return filled(PARAMS, overrides, OWNER)


def downsample(points: np.ndarray, colors: np.ndarray,
               size: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean point and colour per ``size`` voxel, and each output's source point count.

    Deterministic (output ordered by voxel key), unlike thread-parallel reductions."""
    return downsample_inverse(points, colors, size)[:3]


def downsample_inverse(points: np.ndarray, colors: np.ndarray, size: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`downsample`, and the output index of every input point."""
    if len(points) == 0:
        return points, colors, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    ijk = np.floor(points / size).astype(np.int64)
    ijk -= ijk.min(axis=0)
    dims = ijk.max(axis=0) + 1
    keys = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    return _mean_by_key(points, colors, keys)


def _mean_by_key(points: np.ndarray, colors: np.ndarray, keys: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mean point and colour per key (in key order), counts, and each input's output."""
    uniq, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    n = len(uniq)
    out_p = np.stack([np.bincount(inverse, points[:, a], n) for a in range(3)], axis=1)
    out_c = np.stack([np.bincount(inverse, colors[:, a], n) for a in range(3)], axis=1)
    return out_p / counts[:, None], out_c / counts[:, None], counts, inverse


def split_neighbours(points: np.ndarray, colors: np.ndarray, inverse: np.ndarray,
                     labels: np.ndarray, prm: Mapping[str, Any], noise: float = 0.0,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Split the downsampled clusters (``labels``) into the same-coloured objects they
    hold, on the full-resolution points (:mod:`perception.shelf_split`; gaps across the
    view show finer there), then downsample again per voxel and part: the cloud,
    colours, counts and labels (numbered in order of first point). Without a split,
    exactly the input cloud and labels. ``noise``: the support's measured depth noise
    (m), which widens what counts as an object's top (none below :data:`NOISELESS`)."""
    params = SplitParams(gap=float(prm["split_gap"]), step=float(prm["split_step"]),
                         max_length=float(prm["max_object_length"]),
                         noise=noise if noise > NOISELESS else 0.0)
    raw = split_labels(points, labels[inverse], params)
    width = int(raw.max()) + 2
    cloud, cloud_colors, counts, first_of = _mean_by_key(points, colors,
                                                         inverse * width + raw + 1)
    out = np.full(len(cloud), -1, dtype=np.int64)
    out[first_of] = raw
    if out.max(initial=-1) >= 0:
        first = np.full(int(out.max()) + 1, len(out))
        np.minimum.at(first, out[out >= 0], np.flatnonzero(out >= 0))
        rank = np.empty(len(first), dtype=np.int64)
        rank[np.argsort(first, kind="stable")] = np.arange(len(first))
        out = np.where(out >= 0, rank[np.clip(out, 0, None)], -1)
    return cloud, cloud_colors, counts, out


_RAYS: dict[bytes, np.ndarray] = {}


def unproject(frame: CameraFrame) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) and colours of every pixel that hit something, in row-major
    pixel order: the same points as :func:`bt_clutter.perception.cloud.frame_to_points`,
    computed as ``eye + depth * ray`` with the per-pixel rays cached per camera (a fixed
    camera renders every frame with the same matrices), about 5x faster."""
    key = frame.view.tobytes() + frame.projection.tobytes() + bytes([frame.width % 256,
                                                                     frame.height % 256])
    rays = _RAYS.get(key)
    eye = camera_eye(frame)
    if rays is None:
        u = np.arange(frame.width, dtype=np.float64)
        v = np.arange(frame.height, dtype=np.float64)
        x_ndc = np.broadcast_to(((2.0 * u - frame.width) / frame.width)[None, :],
                                (frame.height, frame.width))
        y_ndc = np.broadcast_to((-(2.0 * (v + 1.0) - frame.height) / frame.height)[:, None],
                                (frame.height, frame.width))
        ndc = np.stack([x_ndc.ravel(), y_ndc.ravel(), np.zeros(x_ndc.size),
                        np.ones(x_ndc.size)])
        world = np.linalg.inv(frame.projection @ frame.view) @ ndc
        direction = (world[:3] / world[3]).T - eye
        forward = -frame.view[2, :3]  # the optical axis in the world
        rays = direction / (direction @ forward)[:, None]
        if len(_RAYS) > 8:
            _RAYS.clear()
        _RAYS[key] = rays
    depth = linear_depth(frame).ravel()
    rgb = frame.rgb.reshape(-1, 3)
    valid = np.isfinite(depth)
    if not valid.all():  # (boolean indexing costs more than the arithmetic: skip it if it can)
        idx = np.flatnonzero(valid)
        depth, rays, rgb = depth[idx], rays[idx], rgb[idx]
    return eye + depth[:, None] * rays, rgb * (1.0 / 255.0)


class _Stages:
    def __init__(self) -> None:
        self.timings: dict[str, float] = {}
        self._t = time.perf_counter()

    def mark(self, stage: str) -> None:
        now = time.perf_counter()
        self.timings[stage] = (now - self._t) * 1000.0
        self._t = now


def merge_fragments(points: np.ndarray, colors: np.ndarray, labels: np.ndarray,
                    depth_scale: float, gap: float, chroma_tolerance: float,
                    sliver_points: int = 0) -> np.ndarray:
    """Join clusters of one colour whose boxes nearly touch (x scaled by ``depth_scale``).

    The camera sees a tall object's top face nearly edge-on: only its far rim
    shows, centimetres behind the front face, and clusters on its own. Two
    objects of the same colour standing this close are taken as one, as the
    thesis' segmentation would (3.6: "incorrectly segmented as one cluster");
    :func:`split_neighbours` then splits them where the points show two objects.
    A cluster of fewer than ``sliver_points`` points also joins one whose footprint
    (x, y) nearly touches its own at any height: a sliver of an upright object seen
    past an occluder's edge, below or above the rest of it.
    """
    k = int(labels.max()) + 1 if len(labels) and labels.max() >= 0 else 0
    if k < 2:
        return labels
    scale = np.array([depth_scale, 1.0, 1.0])
    lo = np.array([points[labels == i].min(axis=0) for i in range(k)]) * scale
    hi = np.array([points[labels == i].max(axis=0) for i in range(k)]) * scale
    chroma = np.array([chromaticity(colors[labels == i]).mean(axis=0) for i in range(k)])
    small = np.bincount(labels[labels >= 0], minlength=k) < sliver_points
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)
             if _near(lo, hi, i, j, gap, small[i] or small[j])
             and np.linalg.norm(chroma[i] - chroma[j]) < chroma_tolerance]
    if not pairs:
        return labels
    rows, cols = np.array(pairs).T
    graph = coo_matrix((np.ones(len(pairs)), (rows, cols)), shape=(k, k))
    _, merged = connected_components(graph, directed=False)
    # Renumber by first cluster, so labels stay in order of their first point.
    _, first = np.unique(merged, return_index=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    merged = rank[merged]
    return np.where(labels >= 0, merged[np.clip(labels, 0, None)], -1)


def _near(lo: np.ndarray, hi: np.ndarray, i: int, j: int, gap: float, small: bool) -> bool:
    """Clusters ``i`` and ``j`` (boxes ``lo``/``hi``) are fragments of one object: their
    boxes nearly touch, or their footprints (x, y) do when one is a sliver, or their
    footprints overlap at any height (two objects cannot stand on one footprint: a
    column of an object seen past an occluder's edge, cut off from the rest of it by
    missing depth along the edge)."""
    apart = np.maximum(lo[j] - hi[i], lo[i] - hi[j])
    return bool(apart[:3 if not small else 2].max() < gap or apart[:2].max() < 0.0)


def _planning_box(support: np.ndarray, plane_z: float, grid_height: float,
                  voxel: float) -> tuple[np.ndarray, np.ndarray]:
    """The support's extent (thesis 3.4.1 c), snapped inwards to whole voxels."""
    lo_xy, hi_xy = support[:, :2].min(axis=0), support[:, :2].max(axis=0)
    n = np.floor((hi_xy - lo_xy) / voxel)
    hi_xy = lo_xy + n * voxel
    return (np.array([lo_xy[0], lo_xy[1], plane_z]),
            np.array([hi_xy[0], hi_xy[1], plane_z + grid_height]))


def _boxes(points: np.ndarray, colors: np.ndarray, counts: np.ndarray, labels: np.ndarray,
           support_z: float, prm: Mapping[str, Any], noise: float = 0.0,
           ) -> tuple[list[ObjectBox], ObjectBox | None]:
    """One box per cluster; the target-coloured cluster of the target's size is the target.

    Size is judged by the footprint and by the top's height above the support: what
    hides part of an object hides its lower part (the camera looks down), so a
    decoy of the target's colour but another height is told apart even half hidden.
    ``noise``: the support's measured depth noise (m; 0 on perfect depth), which makes
    the extents robust (:func:`~bt_clutter.perception.table.point_bounds`)."""
    objects: list[ObjectBox] = []
    target: ObjectBox | None = None
    chroma = chromaticity(colors)
    t_chroma = np.asarray(prm["target_chroma"], dtype=float)
    t_size = np.asarray(prm["target_size"], dtype=float)
    for k in range(int(labels.max()) + 1 if len(labels) else 0):
        idx = labels == k
        pts = points[idx]
        lo, hi = point_bounds(pts, noise)
        if hi[2] - support_z < float(prm["min_object_height"]):
            continue  # (noisy support pixels a few mm up, e.g. where the back wall meets it)
        color = colors[idx].mean(axis=0)
        pixels = int(counts[idx].sum())
        is_target_color = float(np.linalg.norm(chroma[idx].mean(axis=0) - t_chroma)) < float(
            prm["target_chroma_tolerance"])
        box_lo, box_hi = lo.copy(), hi.copy()
        occluded = bool(lo[2] > support_z + float(prm["touch_tolerance"]))
        if occluded:
            box_lo[2] = support_z
        else:
            box_lo[2] = max(box_lo[2], support_z)
        extent, tol = hi - lo, float(prm["target_size_tolerance"])
        fits = is_target_color and bool(
            max(extent[0], extent[1]) <= np.hypot(t_size[0], t_size[1]) + tol
            and abs(hi[2] - support_z - t_size[2]) <= tol)
        deepened = False
        if fits:
            # The target's size is known: its box is the known size behind what is seen.
            box_hi[0] = max(box_hi[0], box_lo[0] + min(t_size[0], t_size[1]))
        elif hi[0] - lo[0] < float(prm["depth_threshold"]):
            box_hi[0] = lo[0] + float(prm["assumed_depth"])
            deepened = True
        box = ObjectBox(len(objects), box_lo, box_hi, lo, hi, color, pixels, occluded, deepened)
        if fits:
            if pixels >= int(prm["min_target_pixels"]) and (target is None
                                                              or pixels > target.points):
                target = ObjectBox(TARGET_ID, box_lo, box_hi, lo, hi, color, pixels, occluded,
                                   False, is_target=True)
            continue  # (a glimpse of the target too small to be sure: neither target nor object)
        objects.append(box)
    objects = [ObjectBox(i, o.lo, o.hi, o.measured_lo, o.measured_hi, o.color, o.points,
                         o.occluded, o.deepened) for i, o in enumerate(objects)]
    return objects, target


def run_pipeline(frame: CameraFrame, previous: ShelfBelief | None,
                 params: Mapping[str, Any], *,
                 rng: np.random.Generator | None = None) -> ShelfBelief:
    """Frame (and the previous belief, for its voxel knowledge) -> belief. ``params``:
    every parameter (:func:`shelf_params`); ``rng``: what the support plane's RANSAC
    draws from unless ``params["seed"]`` pins it."""
    check_filled(PARAMS, params, OWNER)
    prm = params
    random = plane_random(prm["seed"], rng)
    st = _Stages()
    eye = camera_eye(frame)
    points, colors = unproject(frame)
    keep = np.flatnonzero(passthrough(points, prm["roi_min"], prm["roi_max"]))
    points, colors = points.take(keep, axis=0), colors.take(keep, axis=0)
    st.mark("cloud")

    # (b) the support: the largest plane near its a-priori height.
    near = np.abs(points[:, 2] - float(prm["support_z"])) < float(prm["support_band"])
    if near.sum() < 50:
        raise ValueError("shelf perception: the support board is not in view")
    plane, _ = fit_table_plane(points[near], distance_threshold=prm["plane_threshold"],
                               iterations=prm["plane_iterations"], rng=random)
    if abs(float(plane[2])) < 0.9:
        raise ValueError("shelf perception: the largest plane near the support height is not "
                         f"horizontal (normal {np.round(plane[:3], 2).tolist()})")
    heights = height_above(points, plane)
    noise = plane_noise(points[near], plane)  # a noisy camera's (about 1e-6 m on perfect depth)
    support = near & (np.abs(heights) < float(prm["plane_threshold"]))
    plane_z = float(-(plane[3] + plane[0] * points[support, 0].mean()
                      + plane[1] * points[support, 1].mean()) / plane[2])
    # (c) the planning bounding box: the support's extent (fixed by the first observation).
    if previous is not None and previous.voxels is not None:
        box_lo, box_hi = previous.box_lo, previous.box_hi
        grid = previous.voxels.grid
    else:
        box_lo, box_hi = _planning_box(points[support], plane_z, float(prm["grid_height"]),
                                       float(prm["voxel_size"]))
        grid = VoxelGrid.from_bounds(box_lo, box_hi, float(prm["voxel_size"]))
    inside = np.all((points[:, :2] >= box_lo[:2]) & (points[:, :2] <= box_hi[:2]), axis=1)
    obj = inside & (heights > float(prm["object_margin"]))
    obj_points, obj_colors = points[obj], colors[obj]
    st.mark("plane")

    # Downsampling, then (d) spatial clustering split by colour.
    cloud, cloud_colors, counts, inverse = downsample_inverse(obj_points, obj_colors,
                                                              float(prm["downsample"]))
    st.mark("downsample")
    labels = np.full(len(cloud), -1, dtype=np.int64)
    if len(cloud):
        # Depth (x) is scaled down in the linking metric: the camera sees top faces nearly
        # edge-on, their rows of points a centimetre or more apart in x.
        scaled = cloud * np.array([float(prm["depth_scale"]), 1.0, 1.0])
        labels = color_clusters(scaled, cloud_colors, radius=float(prm["cluster_gap"]),
                                color_weight=float(prm["color_weight"]), z_scale=1.0,
                                min_points=int(prm["min_cluster_points"]),
                                attach_radius=2.5 * float(prm["cluster_gap"]))
    labels = merge_fragments(cloud, cloud_colors, labels, float(prm["depth_scale"]),
                             float(prm["fragment_gap"]), float(prm["fragment_chroma"]),
                             int(prm["sliver_points"]))
    if len(cloud):
        cloud, cloud_colors, counts, labels = split_neighbours(obj_points, obj_colors, inverse,
                                                               labels, prm, noise)
    objects, target = _boxes(cloud, cloud_colors, counts, labels, plane_z, prm, noise)
    colour_only = False
    if target is None and prm["shadow_target"]:
        target = target_in_shadow(frame, plane_z, prm)
        colour_only = target is not None
    st.mark("clusters")

    everything = objects + ([target] if target is not None else [])
    voxels = update_voxels(previous.voxels if previous is not None else None, grid, frame,
                           np.array([o.lo for o in everything]).reshape(-1, 3),
                           np.array([o.hi for o in everything]).reshape(-1, 3))
    remembered = False
    if (target is None and prm["remember_target"] and previous is not None
            and previous.target is not None):
        target = remembered_target(previous.target, objects, voxels)
        if target is not None:
            remembered, colour_only = True, previous.target_colour_only
            voxels = replace(voxels, occupied=voxels.occupied | voxels.grid.in_boxes(
                target.lo[None], target.hi[None]))
    st.mark("voxels")
    stride = max(1, int(support.sum()) // 3000)
    return ShelfBelief(
        stamp=frame.stamp, plane=plane, support_z=plane_z, box_lo=box_lo, box_hi=box_hi,
        camera_eye=eye, objects=objects, target=target, target_remembered=remembered,
        target_colour_only=colour_only, voxels=voxels,
        cloud=cloud[labels >= 0], cloud_colors=cloud_colors[labels >= 0],
        support_points=points[support][::stride], timings_ms=st.timings)


# The remembered target has left when more than this share of its box is seen free.
LEFT_FREE = 0.5


def remembered_target(last: ObjectBox, objects: list[ObjectBox],
                      voxels: VoxelBelief) -> ObjectBox | None:
    """The target ``last`` seen, still believed where it stood, or None when this frame says
    it is not there: its box mostly seen free (``voxels``, this frame's carving included),
    or an object perceived now standing on half its footprint. The target does not move by
    itself; a frame can miss it (a projector shadow moving with the noise, or an object
    moved in front of it)."""
    inside = voxels.grid.in_boxes(last.lo[None], last.hi[None])
    if not inside.any() or float(voxels.seen_free[inside].mean()) > LEFT_FREE:
        return None
    area = float(np.prod(np.maximum(last.hi[:2] - last.lo[:2], 1e-9)))
    for o in objects:
        overlap = np.maximum(np.minimum(o.hi[:2], last.hi[:2]) - np.maximum(o.lo[:2], last.lo[:2]),
                             0.0)
        if float(np.prod(overlap)) > 0.5 * area:
            return None
    return last


def _as_frame(observation: Any) -> CameraFrame:
    if isinstance(observation, CameraFrame):
        return observation
    value = getattr(observation, "frame", None)
    if isinstance(value, CameraFrame):
        return value
    raise TypeError(f"shelf perception needs a CameraFrame, got {type(observation).__name__}")


@register_perception("shelf", params=PARAMS, worlds=("shelf",))
def perceive(frame: CameraFrame | Any, previous: ShelfBelief | None = None, *,
             rng: np.random.Generator | None = None, **params: Any) -> ShelfBelief:
    """Shelf belief from one front-camera frame: support, planning box, object boxes, the
    target if seen, and the voxel belief carried over from ``previous``. ``params``:
    every parameter, filled (by the loader, or :func:`shelf_params`)."""
    prev = previous if isinstance(previous, ShelfBelief) else None
    return run_pipeline(_as_frame(frame), prev, params, rng=rng)
