"""Shelf scenes: the objects a shelf search starts with, generated (seeded) or from a file.

A scene is a list of :class:`ShelfObjectSpec`: upright boxes and cylinders
standing on the shelf's support board (:data:`bt_clutter.domain.shelf.SHELF`),
one of them the target (a 0.04 x 0.04 x 0.10 m "salt shaker" in the target's
colour, Fig. 3.10). Objects come from a small catalogue of kitchen things
(:data:`KINDS`); two of them (``cereal_box``, ``pot``) are wider than the
Panda's 8 cm grip and can only be pushed.

The generator thinks of the shelf as a grid of ``columns`` (along Y) by
``rows`` (depth, along X, row 0 at the front), one object per cell with a
little jitter: the *target depth* is the number of objects standing in front
of the target in its column, and an object is *hidden* when the cell in
front of it is occupied. (Issue 13's contextual search can read the same
cells as MRF sites: :func:`cell_of`.)

    >>> scene = generate_shelf_scene(n_objects=5, target_depth=1, hidden=1, seed=3)
    >>> len(scene.objects), scene.target.kind
    (6, 'salt_shaker')
    >>> validate_objects(scene.objects)
    []

Everything here is pure (no pybullet): the same arguments give the same scene.
Scene files are read by :func:`bt_clutter.sim.shelf_scene_file.load_shelf_scene`
(``docs/shelf-format.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from bt_clutter.domain.front_cells import COLUMN_INSET, FRONT_GAP, ROW_DEPTH
from bt_clutter.domain.shelf import CAMERA_EYE, SHELF, SHELF_COLORS, TARGET, ShelfLayout
from bt_clutter.geometry.shelf import segments_hit_boxes

SHAPES = ("box", "cylinder")


@dataclass(frozen=True)
class Kind:
    """A catalogue entry: shape, size (box: x, y, height; cylinder: diameter, diameter,
    height), category (for contextual search) and mass."""

    shape: str
    size: tuple[float, float, float]
    category: str
    mass: float


KINDS: dict[str, Kind] = {
    "salt_shaker": Kind("box", TARGET.size, "spice", 0.08),
    "juice_box": Kind("box", (0.05, 0.065, 0.17), "drink", 0.15),
    "tea_box": Kind("box", (0.06, 0.06, 0.14), "breakfast", 0.10),
    "can": Kind("cylinder", (0.064, 0.064, 0.13), "canned", 0.15),
    "bottle": Kind("cylinder", (0.06, 0.06, 0.21), "drink", 0.15),
    "cereal_box": Kind("box", (0.06, 0.12, 0.22), "breakfast", 0.20),
    "pot": Kind("cylinder", (0.09, 0.09, 0.14), "cookware", 0.25),
}
TARGET_KIND = "salt_shaker"
# Kinds too wide for the Panda's 8 cm grip (push only) and kinds tall enough to hide the
# target from the camera (every kind but the target).
LARGE_KINDS = ("cereal_box", "pot")
GRASPABLE_KINDS = ("juice_box", "tea_box", "can", "bottle")
OCCLUDER_KINDS = GRASPABLE_KINDS + LARGE_KINDS
OBJECT_COLORS = tuple(c for c in SHELF_COLORS if c != TARGET.color_name)

# A decoy (a non-target object of the target's colour) must be this much taller or lower
# than the target: twice shelf perception's target_size_tolerance, which identifies the
# target by colour, footprint and the height of its top (seen even when its lower part is
# hidden; a footprint is not: half hidden, a wider decoy looks like the target).
DECOY_HEIGHT_MARGIN = 0.03

# Gap kept between objects, and between objects and the shelf's walls (m).
CLEARANCE = 0.004
WALL_MARGIN = 0.005
# Random offset of an object from its cell centre (m) and yaw of boxes (rad).
JITTER = 0.008
BOX_YAW = 0.15
# The grid (one source with the contextual shelf's cells, bt_clutter.domain.front_cells):
# front-row objects stand FRONT_GAP behind the shelf's front edge (plus up to FRONT_JITTER),
# in line, with room in front of them; rows are ROW_DEPTH deep; the columns keep
# COLUMN_INSET from the side walls at the middle row (room for the hand's housing, 10.6 cm
# either side of the grasp, in front of an object in an outer column, the second row too).
FRONT_JITTER = 0.01


@dataclass(frozen=True)
class ShelfObjectSpec:
    """One object of a shelf scene, standing upright on the support board."""

    kind: str  # catalogue name, or "custom"
    shape: str  # "box" | "cylinder"
    size: tuple[float, float, float]  # box: x, y, height; cylinder: diameter, diameter, height
    color: str  # key of SHELF_COLORS
    x: float  # centre of the footprint, world frame
    y: float
    yaw: float = 0.0  # radians about the vertical
    category: str = ""
    target: bool = False
    mass: float = 0.15  # kg
    line: int | None = None  # where it came from in a scene file (for errors)
    col: int | None = None

    @property
    def height(self) -> float:
        return self.size[2]

    def half_extents_xy(self) -> tuple[float, float]:
        """Half sizes of the axis-aligned box around the footprint."""
        if self.shape == "cylinder":
            return self.size[0] / 2.0, self.size[0] / 2.0
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        c, s = abs(math.cos(self.yaw)), abs(math.sin(self.yaw))
        return hx * c + hy * s, hx * s + hy * c


@dataclass
class ShelfScene:
    """What a shelf scene describes: the objects (exactly one of them the target)."""

    objects: list[ShelfObjectSpec]
    name: str = ""
    source: str | None = None  # the file it came from
    generate: dict[str, Any] | None = field(default=None)  # generator arguments, if generated
    layout: ShelfLayout = SHELF

    @property
    def target(self) -> ShelfObjectSpec:
        return next(o for o in self.objects if o.target)

    @property
    def target_index(self) -> int:
        return next(i for i, o in enumerate(self.objects) if o.target)


def make_object(kind: str, color: str, x: float, y: float, yaw: float = 0.0, *,
                target: bool = False, line: int | None = None,
                col: int | None = None) -> ShelfObjectSpec:
    """A catalogue object; raises KeyError for an unknown kind."""
    k = KINDS[kind]
    return ShelfObjectSpec(kind, k.shape, k.size, color, float(x), float(y), float(yaw),
                           k.category, target, k.mass, line, col)


def make_target(x: float, y: float, yaw: float = 0.0) -> ShelfObjectSpec:
    return make_object(TARGET_KIND, TARGET.color_name, x, y, yaw, target=True)


# --------------------------------------------------------------------------- geometry


def _corners(o: ShelfObjectSpec) -> np.ndarray:
    hx, hy = o.size[0] / 2.0, o.size[1] / 2.0
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return local @ np.array([[c, s], [-s, c]]) + np.array([o.x, o.y])


def footprint_gap(a: ShelfObjectSpec, b: ShelfObjectSpec) -> float:
    """Horizontal gap between two footprints (negative when they overlap).

    Circles against circles are exact; a box against anything uses the
    separating-axis test on the box's axes and the centre line, a lower bound
    of the true distance (so a positive gap really is free space).
    """
    ca, cb = np.array([a.x, a.y]), np.array([b.x, b.y])
    if a.shape == "cylinder" and b.shape == "cylinder":
        return float(np.linalg.norm(cb - ca) - (a.size[0] + b.size[0]) / 2.0)
    axes = []
    for o in (a, b):
        if o.shape == "box":
            axes += [(math.cos(o.yaw), math.sin(o.yaw)), (-math.sin(o.yaw), math.cos(o.yaw))]
    d = cb - ca
    if np.linalg.norm(d) > 1e-12:
        axes.append(tuple(d / np.linalg.norm(d)))

    def extent(o: ShelfObjectSpec, axis: np.ndarray) -> tuple[float, float]:
        if o.shape == "cylinder":
            c = float(np.array([o.x, o.y]) @ axis)
            return c - o.size[0] / 2.0, c + o.size[0] / 2.0
        proj = _corners(o) @ axis
        return float(proj.min()), float(proj.max())

    best = -np.inf
    for ax in axes:
        u = np.asarray(ax, dtype=float)
        lo_a, hi_a = extent(a, u)
        lo_b, hi_b = extent(b, u)
        best = max(best, lo_b - hi_a, lo_a - hi_b)
    return float(best)


def cell_centers(layout: ShelfLayout = SHELF, columns: int = 4, rows: int = 3,
                 eye: Sequence[float] = CAMERA_EYE) -> np.ndarray:
    """``(rows, columns, 2)`` centres (x, y) of the grid cells, row 0 at the front.

    Rows are bands of :data:`ROW_DEPTH` behind a free strip of :data:`FRONT_GAP` at the
    front; columns are sectors of the camera's view
    (equal widths at mid-depth), so the cells of one column line up along the
    camera's rays and an object in a cell hides the cells behind it.
    """
    xs = layout.front_x + FRONT_GAP + ROW_DEPTH / 2.0 + np.arange(rows) * ROW_DEPTH
    x_mid = float(xs[len(xs) // 2])
    span = layout.half_width - COLUMN_INSET
    y_mid = layout.center_y - span + (np.arange(columns) + 0.5) * (2.0 * span / columns)
    scale = (xs - eye[0]) / (x_mid - eye[0])
    ys = eye[1] + (y_mid[None, :] - eye[1]) * scale[:, None]
    return np.stack([np.broadcast_to(xs[:, None], ys.shape), ys], axis=-1)


def cell_of(o: ShelfObjectSpec, layout: ShelfLayout = SHELF, columns: int = 4, rows: int = 3,
            eye: Sequence[float] = CAMERA_EYE) -> tuple[int, int]:
    """``(row, column)`` of the grid cell (:func:`cell_centers`) holding the object's centre."""
    r = int(np.clip(np.floor((o.x - layout.front_x - FRONT_GAP) / ROW_DEPTH), 0, rows - 1))
    x_mid = float(cell_centers(layout, columns, rows, eye)[rows // 2, 0, 0])
    y_mid = eye[1] + (o.y - eye[1]) * (x_mid - eye[0]) / max(o.x - eye[0], 1e-6)
    span = layout.half_width - COLUMN_INSET
    c = int(np.clip((y_mid - layout.center_y + span) / (2.0 * span / columns), 0, columns - 1))
    return r, c


# --------------------------------------------------------------------------- validation


@dataclass(frozen=True)
class ShelfProblem:
    """One thing wrong with a shelf scene: which objects (indices) and what."""

    objects: tuple[int, ...]
    message: str


def validate_objects(objects: Sequence[ShelfObjectSpec], layout: ShelfLayout = SHELF, *,
                     clearance: float = 0.0,
                     name: Callable[[int], str] = lambda i: f"object {i}") -> list[ShelfProblem]:
    """Every problem of a scene: not exactly one target, a decoy (another object in the
    target's colour) of nearly the target's height, unknown colour or shape, outside the
    shelf or too tall for it, overlapping.

    Shared by the generator's tests and the scene-file loader (which names objects by
    their line through ``name``)."""
    problems: list[ShelfProblem] = []
    targets = [i for i, o in enumerate(objects) if o.target]
    if len(targets) != 1:
        problems.append(ShelfProblem(tuple(targets), (
            "a shelf scene needs exactly one object with target: true (the searched object), "
            f"this one has {len(targets)}")))
    lo, hi = layout.interior_min, layout.interior_max
    for i, o in enumerate(objects):
        if o.shape not in SHAPES:
            problems.append(ShelfProblem((i,), f"{name(i)} has an unknown shape {o.shape!r}"))
            continue
        if o.color not in SHELF_COLORS:
            problems.append(ShelfProblem((i,), f"{name(i)} has an unknown colour {o.color!r}"))
        target_height = TARGET.size[2]  # what perception knows of the target, a priori
        if (not o.target and o.color == TARGET.color_name
                and abs(o.height - target_height) < DECOY_HEIGHT_MARGIN - 1e-9):
            problems.append(ShelfProblem((i,), (
                f"{name(i)} is {o.color} like the target and {o.height:.3f} m tall, within "
                f"{DECOY_HEIGHT_MARGIN * 100:.0f} cm of the target's {target_height:.3f} m; the "
                "robot tells the target by its colour and size (when partly hidden, by the "
                "height of its top), so a decoy of its colour must be at least "
                f"{DECOY_HEIGHT_MARGIN * 100:.0f} cm taller or lower")))
        if min(o.size) <= 0:
            problems.append(ShelfProblem((i,), f"{name(i)} has a size that is not positive"))
            continue
        if o.height > layout.clear_height - 0.02:
            problems.append(ShelfProblem((i,), (
                f"{name(i)} is {o.height:.3f} m tall; the shelf is {layout.clear_height:.2f} m "
                "high inside (objects must be at least 2 cm lower)")))
        hx, hy = o.half_extents_xy()
        if (o.x - hx < lo[0] + WALL_MARGIN - 1e-9 or o.x + hx > hi[0] - WALL_MARGIN + 1e-9
                or o.y - hy < lo[1] + WALL_MARGIN - 1e-9 or o.y + hy > hi[1] - WALL_MARGIN + 1e-9):
            problems.append(ShelfProblem((i,), (
                f"{name(i)} at ({o.x:.3f}, {o.y:.3f}) does not stand inside the shelf "
                f"(x {lo[0]:.2f}..{hi[0]:.2f}, y {lo[1]:.2f}..{hi[1]:.2f}, "
                f"{WALL_MARGIN * 1000:.0f} mm from the walls)")))
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            a, b = objects[i], objects[j]
            if a.shape in SHAPES and b.shape in SHAPES and min(a.size) > 0 and min(b.size) > 0:
                gap = footprint_gap(a, b)
                if gap < clearance - 1e-9:
                    problems.append(ShelfProblem((i, j), (
                        f"{name(j)} overlaps {name(i)} (footprints "
                        f"{'overlap' if gap < 0 else 'closer than the clearance'} by "
                        f"{abs(min(gap, 0.0)) * 1000:.1f} mm)")))
    return problems


# --------------------------------------------------------------------------- generator


def generate_shelf_scene(n_objects: int = 5, target_depth: int = 1, hidden: int | None = None,
                         large: int | None = None, seed: int = 0, columns: int = 4,
                         rows: int = 3, layout: ShelfLayout = SHELF,
                         attempts: int = 200) -> ShelfScene:
    """A random scene of ``n_objects`` objects plus the target (seeded).

    ``target_depth``: how many objects stand in front of the target in its
    column (0: the target is in plain view). ``hidden``: how many of the other
    objects stand behind an occupied cell (default: a random feasible number;
    the ``target_depth - 1`` occluders behind the front one count). ``large``:
    how many push-only objects (default: one when there are at least 3).
    Raises ValueError when the request cannot fit.
    """
    if n_objects < 0 or target_depth < 0:
        raise ValueError("n_objects and target_depth must not be negative")
    if target_depth >= rows:
        raise ValueError(f"target_depth {target_depth} needs more than {rows} depth rows")
    if n_objects < target_depth:
        raise ValueError(f"target_depth {target_depth} needs at least that many objects "
                         f"in front of the target, got n_objects={n_objects}")
    if n_objects + 1 > columns * rows:
        raise ValueError(f"{n_objects} objects and the target do not fit in {columns} x {rows} cells")
    rng = np.random.default_rng(seed)
    min_hidden = max(0, target_depth - 1)
    others = n_objects - target_depth
    if hidden is None:
        hidden = int(rng.integers(min_hidden, min_hidden + max(1, others // 2 + 1)))
    if hidden < min_hidden:
        raise ValueError(f"target_depth {target_depth} hides {min_hidden} objects already; "
                         f"hidden={hidden} is too few")
    if hidden - min_hidden > others:
        raise ValueError(f"hidden={hidden} needs more objects than n_objects={n_objects}")
    if large is None:
        large = 1 if n_objects >= 3 else 0
    if large > n_objects:
        raise ValueError(f"large={large} exceeds n_objects={n_objects}")
    args = {"n_objects": n_objects, "target_depth": target_depth, "hidden": hidden,
            "large": large, "seed": seed, "columns": columns, "rows": rows}
    for _ in range(attempts):
        objects = _try_scene(rng, n_objects, target_depth, hidden, large, columns, rows, layout)
        if objects is not None:
            return ShelfScene(objects, name=f"shelf-{n_objects}-d{target_depth}-s{seed}",
                              generate=args, layout=layout)
    raise ValueError(f"no valid scene found in {attempts} attempts for {args}")


def _try_scene(rng: np.random.Generator, n_objects: int, depth: int, hidden: int, large: int,
               columns: int, rows: int, layout: ShelfLayout) -> list[ShelfObjectSpec] | None:
    occupied = np.zeros((rows, columns), dtype=bool)
    tc = int(rng.integers(columns))
    cells: list[tuple[int, int]] = [(r, tc) for r in range(depth)]
    occupied[:depth, tc] = True
    occupied[depth, tc] = True  # the target
    remaining = n_objects - depth
    need_hidden = hidden - max(0, depth - 1)
    need_visible = remaining - need_hidden

    def free_cells(pred: Callable[[int, int], bool]) -> list[tuple[int, int]]:
        return [(r, c) for r in range(rows) for c in range(columns)
                if not occupied[r, c] and c != tc and pred(r, c)]

    while need_hidden > 0 or need_visible > 0:
        behind = free_cells(lambda r, c: r > 0 and occupied[r - 1, c])
        in_view = free_cells(lambda r, c: not occupied[:r, c].any())
        if need_hidden > 0 and behind:
            cell = behind[int(rng.integers(len(behind)))]
            need_hidden -= 1
        elif need_visible > 0 and in_view:
            # Prefer the front row while hidden objects still need something to hide behind.
            front = [rc for rc in in_view if rc[0] == 0]
            pool = front if need_hidden > 0 and front else in_view
            cell = pool[int(rng.integers(len(pool)))]
            need_visible -= 1
        else:
            return None
        occupied[cell] = True
        cells.append(cell)
    centers = cell_centers(layout, columns, rows)
    kinds = _kinds(rng, cells, depth, large)
    colors = [OBJECT_COLORS[i] for i in rng.permutation(len(OBJECT_COLORS))]
    objects: list[ShelfObjectSpec] = []
    for i, ((r, c), kind) in enumerate(zip(cells, kinds, strict=True)):
        jx, jy = rng.uniform(-JITTER, JITTER, size=2)
        yaw = float(rng.uniform(-BOX_YAW, BOX_YAW)) if KINDS[kind].shape == "box" else 0.0
        x, y = centers[r, c]
        if r == 0:  # the front row stands in line near the front, as on a stocked shelf
            half_depth = make_object(kind, "grey", 0.0, 0.0, yaw).half_extents_xy()[0]
            x = layout.front_x + FRONT_GAP + half_depth
            jx = rng.uniform(0.0, FRONT_JITTER)
        objects.append(make_object(kind, colors[i % len(colors)], x + jx, y + jy, yaw))
    jx, jy = rng.uniform(-JITTER, JITTER, size=2)
    x, y = centers[depth, tc]
    target = make_target(x + jx, y + jy, float(rng.uniform(-math.pi / 4, math.pi / 4)))
    objects.insert(depth, target)  # file order: front to back in the target's column first
    objects = [_fit(o, layout) for o in objects]
    if validate_objects(objects, layout, clearance=CLEARANCE):
        return None
    if depth > 0 and visible_points(objects, depth, CAMERA_EYE) > 0:
        return None  # jitter and perspective left part of the target in view
    return objects


def occluder_box(o: ShelfObjectSpec, support_z: float) -> tuple[np.ndarray, np.ndarray]:
    """A box inside the object (cylinders: the square inscribed in their circle, a
    little smaller), so that what it hides the object surely hides."""
    if o.shape == "cylinder":
        h = o.size[0] / 2.0 * 0.70
        hx = hy = h
    else:
        hx, hy = o.half_extents_xy()
        if abs(math.sin(2.0 * o.yaw)) > 1e-6:  # a turned box: its inscribed aligned box
            hx, hy = o.size[0] / 2.0 * 0.8, o.size[1] / 2.0 * 0.8
    return (np.array([o.x - hx, o.y - hy, support_z]),
            np.array([o.x + hx, o.y + hy, support_z + o.height]))


def visible_points(objects: Sequence[ShelfObjectSpec], target_index: int,
                   eye: Sequence[float], layout: ShelfLayout = SHELF, n: int = 6) -> int:
    """How many of ``n`` x ``n`` points on each face of the target the camera could see
    past the other objects (the faces towards the camera: front, top and the side facing
    it)."""
    t = objects[target_index]
    hx, hy = t.half_extents_xy()
    z0, z1 = layout.support_z + 0.005, layout.support_z + t.height - 0.002
    u = (np.arange(n) + 0.5) / n
    faces = []
    gy, gz = np.meshgrid(t.y - hy + u * 2 * hy, z0 + u * (z1 - z0))
    faces.append(np.stack([np.full(gy.size, t.x - hx - 0.001), gy.ravel(), gz.ravel()], 1))
    gx, gy = np.meshgrid(t.x - hx + u * 2 * hx, t.y - hy + u * 2 * hy)
    faces.append(np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z1 + 0.001)], 1))
    side = t.y + hy + 0.001 if eye[1] > t.y else t.y - hy - 0.001
    gx, gz = np.meshgrid(t.x - hx + u * 2 * hx, z0 + u * (z1 - z0))
    faces.append(np.stack([gx.ravel(), np.full(gx.size, side), gz.ravel()], 1))
    pts = np.vstack(faces)
    others = [o for i, o in enumerate(objects) if i != target_index]
    if not others:
        return len(pts)
    boxes = [occluder_box(o, layout.support_z) for o in others]
    hit = segments_hit_boxes(np.asarray(eye, dtype=float), pts, np.array([b[0] for b in boxes]),
                             np.array([b[1] for b in boxes]))
    return int((~hit.any(axis=1)).sum())


def _kinds(rng: np.random.Generator, cells: list[tuple[int, int]], depth: int,
           large: int) -> list[str]:
    """A kind per cell: ``large`` push-only objects anywhere, the rest graspable."""
    n = len(cells)
    kinds = [GRASPABLE_KINDS[int(rng.integers(len(GRASPABLE_KINDS)))] for _ in range(n)]
    for i in rng.permutation(n)[:large]:
        kinds[int(i)] = LARGE_KINDS[int(rng.integers(len(LARGE_KINDS)))]
    return kinds


def _fit(o: ShelfObjectSpec, layout: ShelfLayout) -> ShelfObjectSpec:
    """Shift an object inwards so it keeps its margin from the shelf's walls."""
    hx, hy = o.half_extents_xy()
    lo, hi = layout.interior_min, layout.interior_max
    m = WALL_MARGIN + 0.001
    x = float(np.clip(o.x, lo[0] + hx + m, hi[0] - hx - m))
    y = float(np.clip(o.y, lo[1] + hy + m, hi[1] - hy - m))
    return replace(o, x=x, y=y)


def with_line(o: ShelfObjectSpec, line: int | None, col: int | None) -> ShelfObjectSpec:
    return replace(o, line=line, col=col)
