"""Seeded generators of tabletop brick scenes (their geometry and checks: :mod:`~bt_clutter.sim.scene_geometry`).

The thesis measures clutter by *occupancy density* ``n / A``: ``n`` bricks
over the area ``A`` of the axis-aligned bounding box of all their footprints
(section 2.6; its scenes have 276.5, 526.3 and 857.1 bricks/m²). The
generators here hit a requested density exactly by construction: they fix a
box of area ``n / density`` around :data:`sim.layout.SCENE_CENTER_XY`, put
bricks against its four sides so the footprints' bounding box *is* that box,
and pack the rest inside it. Dense scenes cannot hold every brick on the
table, so some bricks are piled on others (``piled`` asks for at least that
many; more are piled when the table area is too small, see
:func:`generate_scene`).

Everything is pure and seeded (a :class:`numpy.random.Generator` per call),
so the same arguments give the same scene, and no simulator is needed:

    >>> from bt_clutter.sim.scene_geometry import occupancy_density, validate_bricks
    >>> bricks = generate_scene(n_bricks=18, density=526.3, piled=2, seed=0)
    >>> round(occupancy_density(bricks), 1)
    526.3
    >>> problems = validate_bricks(bricks)  # [] -- no overlaps, all supported
    >>> problems
    []

Conventions (as :mod:`~bt_clutter.sim.scene_geometry`): ``BrickSpec.z`` is the
brick centre's height above the table top; ``yaw`` is in radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.domain.tabletop import (
    SCENE_CENTER_XY,
    SCENE_MAX_HALF_EXTENTS,
)
from bt_clutter.sim.scene_geometry import (
    CLEARANCE,
    MIN_SUPPORT,
    footprint_gap,
    half_extents,
    level,
    rectangle_gaps,
    support_fraction,
)

# Gap between bricks of the pathological, tightly packed scene (m).
PATHOLOGICAL_GAP = 0.0015
# Piles are at most this many bricks high.
MAX_PILE_HEIGHT = 3

YAW_MODES = ("random", "aligned")


# --------------------------------------------------------------------------- generators


def _assign(values: Sequence[str], n: int, rng: np.random.Generator,
            weights: Sequence[float] | None = None) -> list[str]:
    """``n`` picks from ``values`` in (rounded) proportion to ``weights``, shuffled."""
    w = np.ones(len(values)) if weights is None else np.asarray(weights, dtype=float)
    counts = np.floor(w / w.sum() * n).astype(int)
    rest = n - counts.sum()
    order = np.argsort(-(w / w.sum() * n - counts), kind="stable")
    counts[order[:rest]] += 1
    out = [v for v, c in zip(values, counts, strict=True) for _ in range(c)]
    rng.shuffle(out)
    return out


def _check_names(values: Sequence[str] | None, known: dict, what: str) -> list[str]:
    if values is None:
        return list(known)
    values = list(values)
    if not values:
        raise ValueError(f"{what}: give at least one")
    for v in values:
        if v not in known:
            raise ValueError(f"unknown {what[:-1]} {v!r}; known: {', '.join(known)}")
    return values


class _Packer:
    """Greedy packing of footprints into a box with vectorised candidate tests.

    Each brick draws a few hundred candidate poses -- free ones anywhere in the
    box, ones flush against a box side, ones against a side of a placed brick
    (flush with one of its ends or slid along it) -- keeps those at least
    :data:`CLEARANCE` from every placed footprint, and when packing tightly
    picks among the candidates snuggest against two things (bricks or sides),
    the classic corner-filling heuristic that keeps space for later bricks.
    """

    def __init__(self, box: tuple[float, float, float, float], rng: np.random.Generator,
                 yaw_mode: str, candidates: int = 240) -> None:
        self.box = box
        self.rng = rng
        self.yaw_mode = yaw_mode
        self.k = candidates
        self.placed: list[BrickSpec] = []

    def _yaws(self, k: int) -> np.ndarray:
        if self.yaw_mode == "aligned":
            return self.rng.integers(0, 2, k) * (math.pi / 2.0)
        return self.rng.uniform(0.0, math.pi, k)

    @staticmethod
    def _ext(yaws: np.ndarray, hl: float, hw: float) -> tuple[np.ndarray, np.ndarray]:
        c, s = np.abs(np.cos(yaws)), np.abs(np.sin(yaws))
        return hl * c + hw * s, hl * s + hw * c

    def candidates(self, size: str, wall: str | None) -> tuple[np.ndarray, np.ndarray]:
        """Candidate centres (k,2) and yaws (k,) inside the box for a brick of ``size``."""
        hl, hw = BRICK_SIZES[size][0] / 2.0, BRICK_SIZES[size][1] / 2.0
        xmin, ymin, xmax, ymax = self.box
        k, rng = self.k, self.rng
        yaws = self._yaws(k)
        m = 0
        if self.placed and wall is None:
            # Neighbour candidates: against a side of a placed brick, roughly aligned with it.
            m = k // 2
            idx = rng.integers(0, len(self.placed), m)
            nb = [self.placed[i] for i in idx]
            jitter = (rng.normal(0.0, math.radians(6.0), m)
                      if self.yaw_mode == "random" else np.zeros(m))
            yaws[:m] = (np.array([b.yaw for b in nb]) + rng.integers(0, 2, m) * (math.pi / 2.0)
                        + jitter)
        ex, ey = self._ext(yaws, hl, hw)
        lo_x, hi_x = xmin + ex, xmax - ex
        lo_y, hi_y = ymin + ey, ymax - ey
        cx = lo_x + rng.random(k) * np.maximum(hi_x - lo_x, 0.0)
        cy = lo_y + rng.random(k) * np.maximum(hi_y - lo_y, 0.0)
        for t in range(m):
            b = nb[t]
            bl, bw = half_extents(b)
            rel = yaws[t] - b.yaw
            # the new brick's extents along the neighbour's own axes
            e_x = hl * abs(math.cos(rel)) + hw * abs(math.sin(rel))
            e_y = hl * abs(math.sin(rel)) + hw * abs(math.cos(rel))
            side = int(rng.integers(0, 4))
            gap = CLEARANCE * 1.02 + (rng.uniform(0.0, 0.003) if rng.random() < 0.5 else 0.0)
            # along the side: flush with either end, or anywhere
            mode = rng.random()
            if side < 2:
                n_off = (bl + e_x + gap) * (1 if side == 0 else -1)
                span = bw - e_y
                t_off = (span if mode < 0.3 else -span if mode < 0.6
                         else rng.uniform(-1, 1) * (bw + e_y) * 0.9)
                lx, ly = n_off, t_off
            else:
                n_off = (bw + e_y + gap) * (1 if side == 2 else -1)
                span = bl - e_x
                t_off = (span if mode < 0.3 else -span if mode < 0.6
                         else rng.uniform(-1, 1) * (bl + e_x) * 0.9)
                lx, ly = t_off, n_off
            c, s = math.cos(b.yaw), math.sin(b.yaw)
            cx[t] = b.x + c * lx - s * ly
            cy[t] = b.y + s * lx + c * ly
        if wall is None:
            # A quarter of the free candidates flush against a side of the box.
            f = np.arange(m, k)
            snap = f[rng.random(len(f)) < 0.25]
            which = rng.integers(0, 4, len(snap))
            cx[snap] = np.where(which == 0, lo_x[snap], np.where(which == 1, hi_x[snap], cx[snap]))
            cy[snap] = np.where(which == 2, lo_y[snap], np.where(which == 3, hi_y[snap], cy[snap]))
        elif wall == "xmin":
            cx = lo_x.copy()
        elif wall == "xmax":
            cx = hi_x.copy()
        elif wall == "ymin":
            cy = lo_y.copy()
        elif wall == "ymax":
            cy = hi_y.copy()
        else:  # a corner: "xmin_ymin", "xmax_ymax", ...
            cx = (lo_x if wall.startswith("xmin") else hi_x).copy()
            cy = (lo_y if wall.endswith("ymin") else hi_y).copy()
        eps = 1e-12
        keep = ((cx >= lo_x - eps) & (cx <= hi_x + eps) & (cy >= lo_y - eps)
                & (cy <= hi_y + eps))
        return np.stack([cx, cy], -1)[keep], yaws[keep]

    def gaps(self, centres: np.ndarray, yaws: np.ndarray, size: str) -> np.ndarray:
        """(k, m) footprint gaps between candidates and the placed bricks."""
        if not self.placed:
            return np.full((len(centres), 0), np.inf)
        h = np.array([BRICK_SIZES[size][0] / 2.0, BRICK_SIZES[size][1] / 2.0])
        oc = np.array([[b.x, b.y] for b in self.placed])
        oy = np.array([b.yaw for b in self.placed])
        oh = np.array([half_extents(b) for b in self.placed])
        return rectangle_gaps(centres[:, None, :], yaws[:, None], np.broadcast_to(h, (len(centres), 1, 2)),
                     oc[None], oy[None], oh[None])

    def place(self, size: str, color: str, wall: str | None, tight: bool) -> BrickSpec | None:
        hl, hw = BRICK_SIZES[size][0] / 2.0, BRICK_SIZES[size][1] / 2.0
        xmin, ymin, xmax, ymax = self.box
        for _ in range(4):
            centres, yaws = self.candidates(size, wall)
            if len(centres) == 0:
                continue
            g = self.gaps(centres, yaws, size)
            ok = (g.min(axis=1) >= CLEARANCE) if g.shape[1] else np.ones(len(centres), bool)
            if not ok.any():
                continue
            idx = np.flatnonzero(ok)
            if tight:
                ex, ey = self._ext(yaws[idx], hl, hw)
                walls = np.stack([centres[idx, 0] - ex - xmin, xmax - centres[idx, 0] - ex,
                                  centres[idx, 1] - ey - ymin, ymax - centres[idx, 1] - ey], -1)
                alls = np.concatenate([g[idx], walls], axis=1)
                two = np.sort(alls, axis=1)[:, :2].sum(axis=1)
                order = idx[np.argsort(two, kind="stable")]
                idx = order[: max(1, len(order) // 10)]
            i = int(self.rng.choice(idx))
            b = BrickSpec(size, color, float(centres[i, 0]), float(centres[i, 1]),
                          BRICK_HEIGHT / 2.0, float(yaws[i] % (2 * math.pi)))
            self.placed.append(b)
            return b
        return None


def _pile(base_bricks: list[BrickSpec], size: str, color: str, box: tuple[float, float, float, float],
          rng: np.random.Generator, yaw_mode: str, tries: int = 200) -> BrickSpec | None:
    """A brick of ``size`` resting on one of ``base_bricks`` (lowest levels first)."""
    hl, hw = BRICK_SIZES[size][0] / 2.0, BRICK_SIZES[size][1] / 2.0
    xmin, ymin, xmax, ymax = box
    by_level: dict[int, list[BrickSpec]] = {}
    for b in base_bricks:
        by_level.setdefault(level(b), []).append(b)
    for lv in sorted(by_level):
        if lv + 1 >= MAX_PILE_HEIGHT:
            break
        supports = by_level[lv]
        same = by_level.get(lv + 1, [])
        for _ in range(tries):
            base = supports[int(rng.integers(0, len(supports)))]
            bl, bw = half_extents(base)
            if yaw_mode == "aligned":
                yaw = base.yaw + float(rng.integers(0, 2)) * math.pi / 2.0
            elif size != base.size or rng.random() < 0.6:
                # a long brick on a short one needs the neighbours' support: stay near aligned
                yaw = base.yaw + float(rng.integers(0, 2)) * math.pi / 2.0 + float(
                    rng.normal(0.0, math.radians(12.0)))
            else:
                yaw = float(rng.uniform(0.0, math.pi))
            lx, ly = rng.uniform(-0.5, 0.5) * bl, rng.uniform(-0.5, 0.5) * bw
            c, s = math.cos(base.yaw), math.sin(base.yaw)
            cand = BrickSpec(size, color, base.x + c * lx - s * ly, base.y + s * lx + c * ly,
                             base.z + BRICK_HEIGHT, yaw % (2 * math.pi))
            ex, ey = hl * abs(math.cos(yaw)) + hw * abs(math.sin(yaw)), hl * abs(math.sin(yaw)) + hw * abs(math.cos(yaw))
            if not (xmin + ex <= cand.x <= xmax - ex and ymin + ey <= cand.y <= ymax - ey):
                continue
            if any(footprint_gap(cand, o) < CLEARANCE for o in same):
                continue
            if support_fraction(cand, supports) < MIN_SUPPORT:
                continue
            return cand
    return None


def _box(n: int, density: float, rng: np.random.Generator) -> tuple[float, float, float, float]:
    area = n / density
    max_w, max_h = 2 * SCENE_MAX_HALF_EXTENTS[0], 2 * SCENE_MAX_HALF_EXTENTS[1]
    if area > max_w * max_h:
        raise ValueError(f"{n} bricks at {density} bricks/m² need {area:.4f} m², more than the "
                         f"reachable scene area {max_w:.2f} x {max_h:.2f} m; lower n_bricks or "
                         f"raise the density")
    # aspect (x/y) near 1, within what the scene area allows
    lo, hi = max(0.7, area / max_h**2), min(1.4, max_w**2 / area)
    aspect = float(rng.uniform(lo, hi)) if lo < hi else math.sqrt(lo * hi)
    w = min(math.sqrt(area * aspect), max_w)
    h = min(area / w, max_h)
    w = area / h
    slack_x, slack_y = SCENE_MAX_HALF_EXTENTS[0] - w / 2, SCENE_MAX_HALF_EXTENTS[1] - h / 2
    cx = SCENE_CENTER_XY[0] + rng.uniform(-1, 1) * min(slack_x, 0.02)
    cy = SCENE_CENTER_XY[1] + rng.uniform(-1, 1) * min(slack_y, 0.02)
    return cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2


def generate_scene(n_bricks: int = 18, density: float = 526.3, piled: int = 2, seed: int = 0,
                   colors: Sequence[str] | None = None, sizes: Sequence[str] | None = None,
                   yaw: str = "random", size_weights: Sequence[float] | None = None,
                   ) -> list[BrickSpec]:
    """A cluttered scene of ``n_bricks`` at occupancy ``density`` (bricks/m²).

    * ``colors`` / ``sizes``: the names to use (default: the whole palette, both
      sizes); bricks get them in balanced proportions, shuffled. ``size_weights``
      biases the size mix (default 2:1 for ``2x2``:``2x4`` when both are used,
      like the thesis' Duplo piles, which keeps dense scenes feasible).
    * ``piled``: at least this many bricks rest on other bricks (piles up to
      :data:`MAX_PILE_HEIGHT` high, each piled brick's centre over the brick
      below and most of its footprint supported). If the table part of the box
      cannot hold the remaining bricks, further bricks are piled; count them
      with :func:`piled_count`.
    * ``yaw``: ``"random"`` (free bricks uniformly oriented, bricks packed against
      a neighbour roughly aligned with it) or ``"aligned"`` (0 or 90 degrees).

    Bricks never overlap (at least :data:`CLEARANCE` apart at the same height) and
    stay inside :data:`sim.layout.SCENE_MAX_HALF_EXTENTS` around
    :data:`sim.layout.SCENE_CENTER_XY`. Raises ``ValueError`` for impossible
    requests (too few bricks, area beyond reach, unknown names).
    """
    if yaw not in YAW_MODES:
        raise ValueError(f"yaw must be one of {YAW_MODES}, not {yaw!r}")
    if n_bricks < 2:
        raise ValueError("a generated scene needs at least 2 bricks")
    if density <= 0:
        raise ValueError("density must be positive")
    if not 0 <= piled <= n_bricks - 2:
        raise ValueError(f"piled must be between 0 and n_bricks - 2 = {n_bricks - 2}")
    color_names = _check_names(colors, COLORS, "colors")
    size_names = _check_names(sizes, BRICK_SIZES, "sizes")
    if size_weights is None and set(size_names) == {"2x2", "2x4"}:
        size_weights = [2.0 if s == "2x2" else 1.0 for s in size_names]
    rng = np.random.default_rng(seed)
    box = _box(n_bricks, density, rng)
    brick_sizes = _assign(size_names, n_bricks, rng, size_weights)
    brick_colors = _assign(color_names, n_bricks, rng)
    for round_ in range(3):
        if round_:  # another box shape (same area) when this one never worked out
            box = _box(n_bricks, density, np.random.default_rng([seed, 1000 + round_]))
        for extra in range(n_bricks - 1 - piled):
            for attempt in range(3):
                sub = np.random.default_rng([seed, round_, extra, attempt])
                scene = _try_scene(box, brick_sizes, brick_colors, piled + extra, sub, yaw)
                if scene is not None:
                    return scene
    raise ValueError(f"could not place {n_bricks} bricks at {density} bricks/m²")


def _try_scene(box: tuple[float, float, float, float], sizes: list[str], colors: list[str],
               piled: int, rng: np.random.Generator, yaw: str) -> list[BrickSpec] | None:
    n = len(sizes)
    # Piled bricks: any; a big brick on top covers little table, a small one is stabler.
    pile_ids = {int(i) for i in rng.permutation(n)[:piled]}
    ground = [i for i in range(n) if i not in pile_ids]
    # Big bricks first: they are the hardest to fit.
    ground.sort(key=lambda i: -BRICK_SIZES[sizes[i]][0])
    walls: list[str | None]
    if len(ground) >= 4:
        walls = ["xmin", "xmax", "ymin", "ymax"]
        rng.shuffle(walls)
    else:
        walls = list(["xmin_ymin", "xmax_ymax"] if rng.random() < 0.5 else ["xmin_ymax", "xmax_ymin"])
    packer = _Packer(box, rng, yaw)
    xmin, ymin, xmax, ymax = box
    coverage = sum(BRICK_SIZES[sizes[i]][0] * BRICK_SIZES[sizes[i]][1] for i in ground) / (
        (xmax - xmin) * (ymax - ymin))
    placed: dict[int, BrickSpec] = {}
    for k, i in enumerate(ground):
        wall = walls[k] if k < len(walls) else None
        b = packer.place(sizes[i], colors[i], wall, tight=coverage > 0.3)
        if b is None:
            return None
        placed[i] = b
    for i in sorted(pile_ids, key=lambda i: rng.random()):
        b = _pile(list(placed.values()), sizes[i], colors[i], box, rng, yaw)
        if b is None:
            return None
        placed[i] = b
    return [placed[i] for i in range(n)]


def pathological_scene(n_bricks: int = 18, seed: int = 0, gap: float = PATHOLOGICAL_GAP,
                       colors: Sequence[str] | None = None) -> list[BrickSpec]:
    """Bricks packed side by side in rows with level tops (thesis Fig. 2.19).

    All bricks lie on the table, axis-aligned, ``gap`` apart (1.5 mm), so a depth
    camera sees one flat slab: perception cannot separate them by height and
    a naive grasp finds no room for the fingers.
    """
    if n_bricks < 1:
        raise ValueError("n_bricks must be at least 1")
    rng = np.random.default_rng(seed)
    color_names = _check_names(colors, COLORS, "colors")
    sizes = _assign(["2x2", "2x4"], n_bricks, rng, [2.0, 1.0])
    cols = _assign(color_names, n_bricks, rng)
    units = sum(1 if s == "2x2" else 2 for s in sizes)
    per_row = max(2, round(math.sqrt(units)))
    rows: list[list[str]] = []
    pool = list(sizes)
    while pool:
        row: list[str] = []
        used = 0
        while pool and used < per_row:
            room = per_row - used
            pick = next((j for j, s in enumerate(pool) if (1 if s == "2x2" else 2) <= room), 0)
            s = pool.pop(pick)
            row.append(s)
            used += 1 if s == "2x2" else 2
        rows.append(row)
    width = BRICK_SIZES["2x2"][1]
    pitch_y = width + gap
    total_y = len(rows) * pitch_y - gap
    y0 = SCENE_CENTER_XY[1] - total_y / 2 + width / 2
    bricks: list[BrickSpec] = []
    k = 0
    for r, row in enumerate(rows):
        lengths = [BRICK_SIZES[s][0] for s in row]
        total_x = sum(lengths) + gap * (len(row) - 1)
        x = SCENE_CENTER_XY[0] - total_x / 2
        for s, length in zip(row, lengths, strict=True):
            bricks.append(BrickSpec(s, cols[k], x + length / 2, y0 + r * pitch_y, BRICK_HEIGHT / 2))
            x += length + gap
            k += 1
    return bricks


def default_scene(seed: int = 0) -> list[BrickSpec]:
    """18 mixed bricks, cluttered at 526.3 bricks/m² with a small pile: what
    ``bt-clutter run trees/sort.yaml`` uses without ``--scene``."""
    return generate_scene(n_bricks=18, density=526.3, piled=2, seed=seed)


def with_line(brick: BrickSpec, line: int | None, col: int | None) -> BrickSpec:
    """``brick`` tagged with its scene-file position."""
    return replace(brick, line=line, col=col)
