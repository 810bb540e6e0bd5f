"""Contextual perception on the shelf: the voxel belief folded into the MRF cells of chapter 4.

The bridge between the shelf search's perception (3.4: support plane, object
clusters, free / occupied / hidden voxels kept across moves) and the contextual
belief (4.4: cells free / occupied / categorized / unknown, LBP on the
co-occurrence MRF). From each :class:`~bt_clutter.beliefs.contextual_frame.ContextualFrame`:

1. the ``shelf`` pipeline (:func:`bt_clutter.perception.shelf.run_pipeline`)
   updates the :class:`~bt_clutter.beliefs.shelf.ShelfBelief`;
2. an object box reaching across a row boundary where its points leave a gap
   is split in two (:func:`split_across_rows`: two objects of one colour, one
   behind the other, linked into one cluster); every perceived object (the
   target, identified by its colour and size, as well) is put in the cell (:class:`~bt_clutter.domain.front_cells.FrontCells`)
   holding its footprint's centre, and gets a persistent label (:func:`track`);
3. a cell without an object is *free* when at most ``free_fraction`` of its
   not-occupied voxels (up to the target's height) are still hidden, else
   *unknown*;
4. the :class:`~bt_clutter.beliefs.search_state.SearchState` is updated
   with these cells and the robot's tray records (the held object), and the
   contextual belief re-inferred (:class:`~bt_clutter.beliefs.contextual.ContextualBelief`).

Labels. Perception numbers clusters afresh on every frame; categories are
learnt per object, so objects keep a label across frames: an object standing
where a labelled one stood (within ``track_distance``) takes its label; an
object in a cell that was known before (free: something was put there) takes
the label of the unplaced object that looks most like it (a relocated or
replaced object); an object in a cell never seen before is new. Nothing here
reads the simulator: the robot's own tray records say what it holds, as the
grid's view says what its second gripper holds.

The per-object features a categorizer looks at (:class:`ObjectFeatures`:
colour, width, height, roundness of the front profile) are measured here from
the cluster's points.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.contextual_frame import ContextualFrame
from bt_clutter.beliefs.contextual_shelf import (
    ContextualShelfBelief,
    ObjectFeatures,
    Track,
)
from bt_clutter.beliefs.search_state import CellStatus, SearchState
from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief
from bt_clutter.cooccurrence.lbp import LBPSettings
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.domain.front_cells import FrontCells
from bt_clutter.domain.shelf import TARGET
from bt_clutter.perception.shelf import run_pipeline
from bt_clutter.perception.shelf import shelf_params as shelf_params_filled

Cell = tuple[int, int]
FREE_FRACTION = 0.2  # a cell with at most this share of hidden voxels is known free
TRACK_DISTANCE = 0.035  # an object this close to a labelled one's place is that one (m)
PROFILE_BIN = 0.004  # y bins of the front profile (m)


def object_features(belief: ShelfBelief, box: ObjectBox) -> ObjectFeatures:
    """Colour, width, height and roundness of a perceived object, from its cluster."""
    lo, hi = box.measured_lo - 0.002, box.measured_hi + 0.002
    pts = belief.cloud
    pts = pts[np.all((pts >= lo) & (pts <= hi), axis=1)] if len(pts) else pts
    width = float(box.measured_hi[1] - box.measured_lo[1])
    height = float(box.measured_hi[2] - belief.support_z)
    return ObjectFeatures(tuple(float(v) for v in box.color), width, height,  # type: ignore[arg-type]
                          front_roundness(pts, belief.support_z), len(pts))


def front_roundness(points: np.ndarray, support_z: float) -> float:
    """How far the front profile bulges towards the camera beyond a straight face (m).

    The front profile is the nearest point (smallest x) per ``PROFILE_BIN`` of y,
    from the points between 2 cm above the support and 2 cm below the top (no top
    face). A box's front face (turned a little) is a straight line; a cylinder's is
    an arc whose middle stands about half its radius in front of the chord. The
    value is the largest distance of the profile in front of its chord (0 when the
    profile is too short to tell)."""
    if len(points) < 8:
        return 0.0
    top = float(points[:, 2].max())
    band = points[(points[:, 2] > support_z + 0.02) & (points[:, 2] < top - 0.02)]
    if len(band) < 8:
        band = points
    bins = np.floor((band[:, 1] - band[:, 1].min()) / PROFILE_BIN).astype(np.int64)
    order = np.argsort(bins, kind="stable")
    bins, xs, ys = bins[order], band[order, 0], band[order, 1]
    starts = np.flatnonzero(np.r_[True, bins[1:] != bins[:-1]])
    front_x = np.minimum.reduceat(xs, starts)
    mid_y = np.add.reduceat(ys, starts) / np.diff(np.r_[starts, len(bins)])
    if len(front_x) < 5:
        return 0.0
    # drop the outermost bins (few points at grazing angles), then compare with the chord
    front_x, mid_y = front_x[1:-1], mid_y[1:-1]
    chord = front_x[0] + (front_x[-1] - front_x[0]) * (mid_y - mid_y[0]) / max(
        mid_y[-1] - mid_y[0], 1e-9)
    return float(max(0.0, np.max(chord - front_x)))


def _appearance_distance(a: ObjectFeatures, b: ObjectFeatures) -> float:
    return float(np.linalg.norm(np.asarray(a.color) - np.asarray(b.color)) / 0.1
                 + abs(a.width - b.width) / 0.01 + abs(a.height - b.height) / 0.015)


def track(previous: ContextualShelfBelief | None, state: SearchState | None,
          objects: Mapping[str, tuple[ObjectBox, ObjectFeatures, Cell]], held: set[str],
          next_label: int) -> tuple[dict[str, str], int]:
    """Labels for this frame's objects (keys: perception ids as strings); see the module
    docstring. Returns id -> label and the next free label number."""
    out: dict[str, str] = {}
    if previous is None or state is None:
        tracks: dict[str, Track] = {}
    else:
        tracks = {k: t for k, t in previous.tracks.items() if k not in held}
    # 1. objects standing where a labelled one stood
    pairs = []
    for oid, (box, _feat, _) in objects.items():
        for label, t in tracks.items():
            d = float(np.hypot(box.center[0] - t.xy[0], box.center[1] - t.xy[1]))
            if d < TRACK_DISTANCE:
                pairs.append((d, oid, label))
    used: set[str] = set()
    for _, oid, label in sorted(pairs):
        if oid in out or label in used:
            continue
        out[oid] = label
        used.add(label)
    # 2. objects in cells known before: a moved or replaced object
    rest = [label for label in tracks if label not in used]
    for oid, (_box, feat, cell) in objects.items():
        if oid in out:
            continue
        known_before = state is not None and state.original[state.index(cell)] >= 0
        if known_before and rest:
            best = min(rest, key=lambda lab: _appearance_distance(feat, tracks[lab].features))
            out[oid] = best
            rest.remove(best)
            continue
        out[oid] = f"obj{next_label}"
        next_label += 1
    return out, next_label


def split_across_rows(belief: ShelfBelief, cells: FrontCells, min_gap: float = 0.012,
                      min_points: int = 8, assumed_depth: float = 0.065) -> ShelfBelief:
    """Split object boxes that reach across a row boundary where their points leave a gap.

    Two objects of one colour standing one behind the other are linked into one
    cluster by the shelf pipeline when the front one's top face nearly touches the
    back one's visible part (same-category neighbours are what the MRF makes
    likely, and categories share colours). A cell search needs them apart: the box
    is cut at the gap in its points' depth nearest the row boundary; the front part
    stands on the support (given ``assumed_depth`` when shallower, as the pipeline
    deepens shallow clusters), the back part is extended down to the support (its
    lower part is hidden)."""
    if len(belief.cloud) == 0:
        return belief
    out: list[ObjectBox] = []
    next_id = max((o.id for o in belief.objects), default=-1) + 1
    changed = False
    for o in belief.objects:
        pts = belief.cloud
        inside = np.all((pts >= o.measured_lo - 1e-6) & (pts <= o.measured_hi + 1e-6), axis=1)
        bounds = [cells.row_band(r)[0] for r in range(1, cells.rows)]
        cut = None
        if inside.sum() >= 2 * min_points and bounds:
            xs = np.sort(pts[inside, 0])
            gaps = np.diff(xs)
            for k in np.argsort(-gaps):
                if gaps[k] < min_gap:
                    break
                mid = (xs[k] + xs[k + 1]) / 2.0
                near = min(bounds, key=lambda b: abs(b - mid))
                if abs(near - mid) < 0.05 and k + 1 >= min_points and len(xs) - k - 1 >= min_points:
                    cut = float(mid)
                    break
        if cut is None:
            out.append(o)
            continue
        changed = True
        for part, front in ((inside & (pts[:, 0] < cut), True), (inside & (pts[:, 0] >= cut), False)):
            p, c = pts[part], belief.cloud_colors[part]
            lo, hi = p.min(axis=0), p.max(axis=0)
            box_lo, box_hi = lo.copy(), hi.copy()
            box_lo[2] = belief.support_z
            if front and hi[0] - lo[0] < assumed_depth:
                box_hi[0] = min(lo[0] + assumed_depth, cut)
            out.append(ObjectBox(o.id if front else next_id, box_lo, box_hi, lo, hi,
                                 c.mean(axis=0), int(part.sum()), occluded=not front,
                                 deepened=front and hi[0] - lo[0] < assumed_depth))
        next_id += 1
    return replace(belief, objects=out) if changed else belief


def cell_hidden_fractions(belief: ShelfBelief, cells: FrontCells,
                          height: float = TARGET.size[2]) -> np.ndarray:
    """``(rows * columns,)`` share of each cell's not-occupied voxels (up to ``height``
    above the support) that are still hidden; 1 for a cell outside the voxel grid."""
    vox = belief.voxels
    if vox is None:
        return np.ones(cells.rows * cells.columns)
    centers = vox.grid.centers()
    low = centers[:, 2] < belief.support_z + height
    masks = cells.masks(centers) & low[None, :]
    open_ = masks & ~vox.occupied[None, :]
    hidden = (open_ & vox.hidden[None, :]).sum(axis=1)
    total = open_.sum(axis=1)
    return np.where(total > 0, hidden / np.maximum(total, 1), 1.0)


def perceive_contextual_shelf(observation: ContextualFrame, previous: Any, model: ContextModel,
                              settings: LBPSettings, method: str = "lbp", *,
                              free_fraction: float = FREE_FRACTION,
                              shelf_params: Mapping[str, Any] | None = None,
                              rng: np.random.Generator | None = None,
                              ) -> ContextualShelfBelief:
    """One contextual frame folded into the belief (see the module docstring).
    ``shelf_params``: the shelf pipeline's, over its defaults; ``rng``: what its RANSAC
    draws from."""
    prev = previous if isinstance(previous, ContextualShelfBelief) else None
    cells = prev.cells if prev is not None else FrontCells(observation.columns, observation.rows)
    shelf = split_across_rows(
        run_pipeline(observation.frame, prev.shelf if prev is not None else None,
                     shelf_params_filled(**(shelf_params or {})), rng=rng),
        cells)
    if observation.target_category not in model.categories:
        raise ValueError(f"target category {observation.target_category!r} is not in the "
                         f"context {model.name!r} ({', '.join(model.categories)})")
    target_state = model.state_of(observation.target_category)
    if prev is not None:
        state = prev.state
    else:
        state = replace(SearchState.empty(cells.rows, cells.columns, target_state,
                                          observation.target_label),
                        placeable=frozenset(range(min(observation.reach_rows, cells.rows)
                                                  * cells.columns)))
    held = {str(r["label"]): r for r in observation.held if "label" in r}

    # 2. perceived objects in their cells (one per cell: the one with more points)
    perceived: dict[str, tuple[ObjectBox, ObjectFeatures, Cell]] = {}
    by_cell: dict[Cell, str] = {}
    for o in shelf.objects:
        cell = cells.cell_of(float(o.center[0]), float(o.center[1]))
        oid = str(o.id)
        other = by_cell.get(cell)
        if other is not None and perceived[other][0].points >= o.points:
            continue
        if other is not None:
            del perceived[other]
        by_cell[cell] = oid
        perceived[oid] = (o, object_features(shelf, o), cell)
    next_label = prev.next_label if prev is not None else 0
    labels, next_label = track(prev, state if prev is not None else None, perceived,
                               set(held), next_label)
    objects_now: dict[Cell, str] = {}
    boxes: dict[str, ObjectBox] = {}
    tracks: dict[str, Track] = dict(prev.tracks) if prev is not None else {}
    for oid, (box, feat, cell) in perceived.items():
        label = labels[oid]
        objects_now[cell] = label
        boxes[label] = box
        tracks[label] = Track(label, (float(box.center[0]), float(box.center[1])), feat)
    if shelf.target is not None:
        t = shelf.target
        cell = cells.cell_of(float(t.center[0]), float(t.center[1]))
        objects_now[cell] = observation.target_label  # the target wins its cell
        boxes[observation.target_label] = t
        tracks[observation.target_label] = Track(
            observation.target_label, (float(t.center[0]), float(t.center[1])),
            object_features(shelf, t))

    # 3. free or unknown from the voxels
    fractions = cell_hidden_fractions(shelf, cells)
    free = [state.cell(i) for i in range(state.n_cells)
            if state.cell(i) not in objects_now and fractions[i] <= free_fraction]
    held_label = next(iter(held), None)
    new_state = state.observed(free, objects_now, (), held_label)
    # an object left a cell that is now seen free or unknown again (moved): forget the cell
    status = new_state.status.copy()
    for i in range(new_state.n_cells):
        if status[i] == CellStatus.OCCUPIED and i not in new_state.occupants:
            status[i] = CellStatus.FREE if fractions[i] <= free_fraction else CellStatus.UNKNOWN
    new_state = replace(new_state, status=status)

    if prev is not None:
        contextual = prev.contextual.updated(new_state)
    else:
        contextual = ContextualBelief.create(new_state, model, settings, method=method)
    return ContextualShelfBelief(shelf, contextual, cells, boxes, tracks,
                                 observation.level_rows, held,
                                 tuple(float(v) for v in fractions),
                                 (prev.observations if prev else 0) + 1, next_label)
