"""Same-coloured neighbours on the shelf: split a colour cluster by gaps, height steps and size.

The shelf pipeline links points by distance and colour (:mod:`perception.shelf`),
with depth (x) shrunk in the metric and fragments of one colour joined, because
the camera sees top faces nearly edge-on (rows of points 2-3 cm apart in x). Two
objects of one colour standing a few centimetres apart then become one cluster.
Three cues tell them apart that one upright box or cylinder cannot show:

1. **A gap across the view** (y, and directions 15 deg from it): the camera
   samples every 2-3 mm across, and no surface lies between two objects (the
   support is removed), so a strip wider than ``gap`` with no point at any
   height runs between two objects.
2. **A height step in depth** (x): what an object hides of one behind it is its
   lower part (the camera looks down), so the highest point of every depth slice
   of one object is its top. Slices whose tops differ by more than ``step`` are
   two objects. (A gap in depth is no cue: top faces are sampled every 2-3 cm.)
3. **Size**: a part longer (along its own axes, the stray pixels of its silhouette
   trimmed) than any object the shelf scenes hold (``max_length``) is two, cut at its
   widest gap away from its ends.

Pure numpy on world points (N, 3) and cluster labels; each part keeps at least
``min_points`` points::

    labels = split_labels(points, labels, SplitParams())
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SplitParams:
    """Thresholds of :func:`split_labels` (metres, raw points)."""

    gap: float = 0.005  # an empty strip across at least this wide separates two objects
    step: float = 0.006  # depth slices whose tops differ by more are two objects
    bin: float = 0.005  # depth slice width for the height profile
    max_length: float = 0.135  # a part longer than this along its own axes is two objects
    max_turn: float = 0.5  # rad: the turns of a part's footprint tried (own_length)
    trim: float = 0.01  # quantile trimmed off either end of a part's extents (stray pixels)
    min_points: int = 50  # every part keeps at least this many points
    min_bin_points: int = 3  # slices with fewer points are ignored (stray points)
    # Under depth noise, slices with fewer points are ignored too: pixels along a
    # silhouette that read the background's depth scatter behind an object a few per
    # slice, while a row of a top face across an object holds about 25 (half of them
    # after edge dropout).
    noisy_bin_points: int = 10
    high_share: float = 0.7  # of the higher side's points in slices near its top
    min_width: float = 0.015  # either side of a gap across spans at least this much
    angles_deg: tuple[float, ...] = (-15.0, 0.0, 15.0)  # gap directions from y
    # The camera's measured depth noise (m, standard deviation; 0 on perfect depth): a
    # noisy slice's top scatters, so "near the top" widens by 2σ (height_step).
    noise: float = 0.0


def split_labels(points: np.ndarray, labels: np.ndarray, params: SplitParams) -> np.ndarray:
    """Labels (-1: none) with every cluster split into the objects it holds; numbered
    0..K-1 in order of each part's first point (deterministic)."""
    out = np.full(len(labels), -1, dtype=np.int64)
    if len(labels) == 0 or labels.max() < 0:
        return out
    parts: list[np.ndarray] = []
    for k in range(int(labels.max()) + 1):
        idx = np.flatnonzero(labels == k)
        if len(idx):
            parts += [idx[p] for p in split_points(points[idx], params)]
    for new, idx in enumerate(sorted(parts, key=lambda a: int(a.min()))):
        out[idx] = new
    return out


def split_points(points: np.ndarray, params: SplitParams, depth: int = 0) -> list[np.ndarray]:
    """Index arrays (into ``points``, sorted) of the objects one cluster holds."""
    every = np.arange(len(points))
    if depth > 6 or len(points) < 2 * params.min_points:
        return [every]
    side = across_gap(points, params)
    if side is None:
        side = height_step(points, params)
    if side is None:
        side = too_long(points, params)
    if side is None:
        return [every]
    out = []
    for mask in (side, ~side):
        sub = every[mask]
        out += [sub[p] for p in split_points(points[sub], params, depth + 1)]
    return out


def across_gap(points: np.ndarray, params: SplitParams) -> np.ndarray | None:
    """One side of the widest empty strip across the view (wider than ``gap``, with
    ``min_points`` either side), over the directions of ``angles_deg``; None if none."""
    best: tuple[float, np.ndarray] | None = None
    for a in np.radians(params.angles_deg):
        s = points[:, 0] * -np.sin(a) + points[:, 1] * np.cos(a)
        cut = _widest_gap(s, params.gap, params.min_points, params.min_width)
        if cut is not None and (best is None or cut[1] > best[0]):
            best = (cut[1], s < cut[0])
    return None if best is None else best[1]


def height_step(points: np.ndarray, params: SplitParams) -> np.ndarray | None:
    """The front side of the cut in x between two tops more than ``step`` apart, or None.

    Each depth slice's highest point is the top of the object it shows, except in
    slices of a few points along a silhouette, or a side seen edge-on (columns that
    cover little across: either side must cover ``min_width`` of y). So a cut is taken
    when the tops either side differ by more than ``step`` and most points of the
    higher side (``high_share``) lie in slices near its top; of such cuts, the one
    where most of the points of *both* sides do (a cut inside the lower object puts
    some of it on the higher side; a cut between an object's face and its own top
    rows leaves those rows with the object behind). Never between two adjacent dense
    slices (``min_points`` each): one face, yawed across a slice boundary.

    Under depth noise (``noise``, the support's measured sigma) slices are judged by
    what many points agree on: a slice's top is a high order statistic, not its
    maximum (:func:`_slice_tops`); slices of fewer than ``noisy_bin_points`` are
    ignored; the tops must differ by ``step`` + sigma; and a cut is taken only where
    a face begins (:func:`_face_begins`: a run of adjacent slices after a gap). Behind
    an object's face, its own top rows and the pixels along its edge that read the
    background's depth leave sparse slices with ragged tops, which would otherwise cut
    the object in two; an object behind shows its face."""
    x = points[:, 0]
    b = np.floor((x - x.min()) / params.bin).astype(np.int64)
    bins, inverse, counts = np.unique(b, return_inverse=True, return_counts=True)
    tops = _slice_tops(points[:, 2], inverse, len(bins), params)
    keep = counts >= (params.min_bin_points if params.noise <= 0.0 else params.noisy_bin_points)
    if keep.sum() < 2:
        return None
    tops, counts, edges = tops[keep], counts[keep], bins[keep]
    y_bin = np.floor(points[:, 1] / params.bin).astype(np.int64)
    cum = np.cumsum(counts)
    total = int(cum[-1])
    face = _face_begins(counts, edges, params.min_points)
    best: tuple[float, float, int] | None = None
    for k in range(1, len(tops)):
        if cum[k - 1] < params.min_points or total - cum[k - 1] < params.min_points:
            continue
        if edges[k] - edges[k - 1] == 1 and min(counts[k - 1], counts[k]) >= params.min_points:
            continue  # dense slices either side: a cut through one face (a yawed front face)
        if params.noise > 0.0 and not face[k]:
            continue  # under noise, only where a face begins: see the docstring
        front_side = b < edges[k]
        cover = min(len(np.unique(y_bin[front_side])), len(np.unique(y_bin[~front_side])))
        if cover * params.bin < params.min_width:  # (how much across each side covers)
            continue
        front, back = tops[:k], tops[k:]
        high = (front, counts[:k]) if front.max() > back.max() else (back, counts[k:])
        diff = abs(float(front.max() - back.max()))
        if diff <= params.step + params.noise:  # (two noisy tops: a wider margin)
            continue
        share = _top_share(high[0], high[1], params)
        low = (back, counts[k:]) if high[0] is front else (front, counts[:k])
        both = min(share, _top_share(low[0], low[1], params))
        if share >= params.high_share and (best is None or (both, diff) > best[:2]):
            best = (both, diff, k)
    if best is None:
        return None
    cut = x.min() + edges[best[2]] * params.bin  # the first slice of the back part
    return x < cut


def _face_begins(counts: np.ndarray, edges: np.ndarray, min_points: int) -> np.ndarray:
    """Per kept slice: whether it begins a run of adjacent slices (consecutive bins)
    holding ``min_points`` points in all, a face (a yawed one spans a few slices)."""
    start = np.ones(len(edges), dtype=bool)
    start[1:] = np.diff(edges) != 1
    run = np.cumsum(start) - 1
    totals = np.bincount(run, weights=counts)
    return start & (totals[run] >= min_points)


def _top_share(tops: np.ndarray, counts: np.ndarray, params: SplitParams) -> float:
    """Share of the points in slices whose top lies near the side's top: its highest
    slice top on perfect depth (within ``step`` / 2); under noise the count-weighted
    median of its slice tops (the level most of its points show, not one slice's
    scatter), within ``step`` / 2 + 2 sigma either way."""
    if params.noise <= 0.0:
        return float(counts[tops >= tops.max() - params.step / 2.0].sum() / counts.sum())
    order = np.argsort(tops)
    cum = np.cumsum(counts[order])
    level = tops[order][int(np.searchsorted(cum, cum[-1] / 2.0))]
    band = params.step / 2.0 + 2.0 * params.noise
    return float(counts[np.abs(tops - level) <= band].sum() / counts.sum())


def _slice_tops(z: np.ndarray, inverse: np.ndarray, n: int, params: SplitParams) -> np.ndarray:
    """Each depth slice's top: its highest point on perfect depth; under noise its
    ``min_bin_points``-th highest, so that one or two points read a neighbour's depth
    or scattered high (a slice's maximum lies sigmas above its top) do not make a step."""
    tops = np.full(n, -np.inf)
    if params.noise <= 0.0:
        np.maximum.at(tops, inverse, z)
        return tops
    order = np.lexsort((-z, inverse))  # by slice, highest first
    first = np.searchsorted(inverse[order], np.arange(n))
    counts = np.bincount(inverse, minlength=n)
    rank = np.minimum(params.min_bin_points, counts) - 1
    tops[:] = z[order][first + rank]
    return tops


def own_length(points: np.ndarray, params: SplitParams) -> float:
    """The longer side (m) of the part's footprint along its own axes: of the frames
    turned by up to ``max_turn`` about the vertical, the one with the smallest footprint,
    each extent between the ``trim`` and 1 - ``trim`` quantiles. A box turned on the
    shelf (a push turns it) is longer along x or y than along its sides (a 12 x 6 cm
    cereal box turned 0.46 rad spans 13.4 cm), and stray pixels along a noisy silhouette
    read centimetres off: taken along x and y, one cereal box spanned 13.5-18 cm and
    was cut in two (a push-only box and a sliver in front of what it hid: five of the
    seven "no valid moves" at 3 objects behind two, 600-episode sweep)."""
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    best = (np.inf, 0.0)
    for a in np.linspace(-params.max_turn, params.max_turn, 2 * int(params.max_turn / 0.05) + 1):
        c, s = np.cos(a), np.sin(a)
        u, v = xy @ np.array([c, s]), xy @ np.array([-s, c])
        lu = float(np.subtract(*np.quantile(u, [1.0 - params.trim, params.trim])))
        lv = float(np.subtract(*np.quantile(v, [1.0 - params.trim, params.trim])))
        if lu * lv < best[0]:
            best = (lu * lv, max(lu, lv))
    return best[1]


def too_long(points: np.ndarray, params: SplitParams) -> np.ndarray | None:
    """A part longer than ``max_length`` along its own axes (:func:`own_length`), cut
    across x or y (where it is longer than that) at its widest gap at least 3 cm from
    either end; None if it is not too long."""
    if (np.ptp(points[:, :2], axis=0) <= params.max_length).all() or (
            own_length(points, params) <= params.max_length):
        return None  # (own_length only where x or y is too long: the rare case, and slow)
    for axis in (0, 1):
        s = points[:, axis]
        if s.max() - s.min() <= params.max_length:
            continue
        inner = (s > s.min() + 0.03) & (s < s.max() - 0.03)
        order = np.sort(s[inner])
        if len(order) < 2:
            cut = float((s.min() + s.max()) / 2.0)
        else:
            i = int(np.argmax(np.diff(order)))
            cut = float((order[i] + order[i + 1]) / 2.0)
        side = s < cut
        if side.sum() >= params.min_points and (~side).sum() >= params.min_points:
            return side
    return None


def _widest_gap(s: np.ndarray, gap: float, min_points: int,
                min_width: float) -> tuple[float, float] | None:
    """(cut, width) of the widest gap between sorted values wider than ``gap`` with at
    least ``min_points`` values spanning ``min_width`` either side; None if none. (A
    surface seen edge-on, sampled centimetres apart, leaves narrow slivers: no side.)"""
    if len(s) < 2 * min_points:
        return None
    order = np.sort(s)
    d = np.diff(order)
    i = np.arange(len(d))
    ok = ((i >= min_points - 1) & (i <= len(d) - min_points)
          & (order[:-1] - order[0] >= min_width) & (order[-1] - order[1:] >= min_width))
    d = np.where(ok, d, 0.0)
    j = int(np.argmax(d))
    if d[j] <= gap:
        return None
    return float((order[j] + order[j + 1]) / 2.0), float(d[j])
