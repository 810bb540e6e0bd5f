"""The contextual grid world of thesis chapter 4: categorized objects in a grid, seen from the front.

As the grid world of 3.2 (:mod:`bt_clutter.sim.grid_world`): ``rows x cols``
cells, at most one object per cell, the camera looks along the columns from
row 0 and sees per column the cells up to and including the first object. Here
every object has a category of a :class:`~bt_clutter.cooccurrence.model.ContextModel`
and a name ("red mug"), one hidden object is the search target (its category
c* is the task the robot is given), and the robot can also hold one removed
object in its second gripper (4.4: relocate, remove, replace).

Worlds are sampled from the context's MRF (eq. 4.1) by Gibbs sampling
(:func:`sample_spec`): each world from its own seeded chain, ``burn_in``
sweeps from a random start, then more sweeps ``thin`` at a time until the
state has an allowed number of objects and a hidden object at the requested
depth (objects in front of it in its column); a chain that has not got there
after ``max_sweeps`` sweeps is dropped for a fresh one. The target is drawn
among the objects at that depth. A state whose front row is full is rejected
(the chain sweeps on): with no free cell in view the robot has nowhere to put
an object, and a world whose two front rows are full cannot be searched at
all; ``ContextualGridSpec.rejected`` counts the states rejected so.

The world is the ground truth; the robot learns categories only by asking a
categorizer (``robot.photograph`` gives the categorizer the object's picture).

    >>> from bt_clutter.cooccurrence.context_file import default_context
    >>> spec = sample_spec(default_context(), 4, 5, objects=(14, 16), depth=2, seed=1)
    >>> w = ContextualGridWorld(spec)
    >>> 14 <= len(spec.objects) <= 16, w.target_depth()
    (True, 2)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from bt_clutter.clock import SimClock
from bt_clutter.cooccurrence.context_file import ContextParam
from bt_clutter.cooccurrence.feasibility import infeasible
from bt_clutter.cooccurrence.gibbs import GibbsChain
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.view import ContextualView, ObjectImage
from bt_clutter.params import Param
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.registry import register_world
from bt_clutter.sim.grid_world import FrontViewGrid
from bt_clutter.yamlsrc import SourceFileError

Cell = tuple[int, int]
TARGET_LABEL = "target"
CELL_PIXELS = 24
# One colour per category (up to 10), free and unseen cells.
CATEGORY_COLORS = [(214, 39, 40), (31, 119, 180), (44, 160, 44), (255, 127, 14), (148, 103, 189),
                   (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]
COLOR_FREE = (235, 235, 235)
COLOR_UNSEEN = (40, 40, 40)


@dataclass(frozen=True)
class WorldObject:
    label: str  # opaque id the camera reports ("obj3", "target")
    category: str
    name: str


@dataclass(frozen=True)
class ContextualGridSpec:
    """A placement: object per cell (category and name) and the target cell."""

    rows: int
    cols: int
    objects: Mapping[Cell, WorldObject]
    target: Cell
    name: str = "contextual-grid"
    sweeps: int = 0  # Gibbs sweeps it took (0 when built by hand)
    rejected: int = 0  # sampled states rejected for a full front row

    def __post_init__(self) -> None:
        if self.target not in self.objects:
            raise ValueError(f"target {list(self.target)} is not an object cell")
        for r, c in self.objects:
            if not (0 <= r < self.rows and 0 <= c < self.cols):
                raise ValueError(f"object cell {[r, c]} outside the {self.rows}x{self.cols} grid")

    @property
    def target_category(self) -> str:
        return self.objects[self.target].category

    def depth(self, cell: Cell) -> int:
        """Objects in front of ``cell`` in its column."""
        r, c = cell
        return sum((k, c) in self.objects for k in range(r))

    @classmethod
    def from_layout(cls, model: ContextModel, layout: list[str], target: Cell,
                    name: str = "hand-built") -> ContextualGridSpec:
        """A world drawn as text, back row first: ``.`` free, ``1..9`` category number."""
        rows, cols = len(layout), len(layout[0].split())
        cats: dict[Cell, int] = {}
        for i, line in enumerate(layout):
            r = rows - 1 - i
            for c, ch in enumerate(line.split()):
                if ch != ".":
                    cats[(r, c)] = int(ch)
        return cls(rows, cols, _objects(model, cats, target), target, name)


def _objects(model: ContextModel, cats: Mapping[Cell, int], target: Cell) -> dict[Cell, WorldObject]:
    """Labels and names for objects given as cell -> category state (1..N_c)."""
    out: dict[Cell, WorldObject] = {}
    used: dict[int, int] = {}
    for k, cell in enumerate(sorted(cats)):
        state = cats[cell]
        category = model.category_of(state)
        names = model.objects[state - 1] if model.objects else ()
        n = used.get(state, 0)
        used[state] = n + 1
        if names:
            name = names[n % len(names)] + (f" {n // len(names) + 1}" if n >= len(names) else "")
        else:
            name = f"{category} {n + 1}"
        out[cell] = WorldObject(TARGET_LABEL if cell == target else f"obj{k}", category, name)
    return out


def _count_ok(n: int, objects: int | tuple[int, int]) -> bool:
    lo, hi = (objects, objects) if isinstance(objects, int) else objects
    return lo <= n <= hi


def _at_depth(x: np.ndarray, rows: int, cols: int, depth: int | None) -> list[Cell]:
    grid = x.reshape(rows, cols) > 0
    ahead: np.ndarray = np.cumsum(grid, axis=0) - grid  # objects in front of each cell
    want = ahead >= 1 if depth is None else ahead == depth
    return [(int(r), int(c)) for r, c in np.argwhere(grid & want)]


def solvable(x: np.ndarray, cols: int) -> bool:
    """A free cell in the front row (row 0) of the joint state ``x``: somewhere to move to."""
    return bool((np.asarray(x)[:cols] == 0).any())


def sample_spec(model: ContextModel, rows: int, cols: int, *, objects: int | tuple[int, int],
                depth: int | None, seed: int, burn_in: int = 200, thin: int = 5,
                max_sweeps: int = 2000, max_chains: int = 50) -> ContextualGridSpec:
    """A world from the MRF (Gibbs, see module doc) with a target at ``depth``."""
    why = infeasible(model, rows, cols, objects, depth)
    if why is not None:  # said in a fraction of a second, not after every chain failed
        raise ValueError(why)
    rng = np.random.default_rng(seed)
    mrf = grid_mrf(model, rows, cols)

    rejected = 0

    def accept(x: np.ndarray) -> bool:
        nonlocal rejected
        if not (_count_ok(int(np.count_nonzero(x)), objects)
                and _at_depth(x, rows, cols, depth)):
            return False
        if solvable(x, cols):
            return True
        rejected += 1
        return False

    for _ in range(max_chains):
        chain = GibbsChain(mrf, rng)
        x = chain.sweep(burn_in)
        ok = accept(x)
        while not ok and chain.sweeps < max_sweeps:
            x = chain.sweep(thin)
            ok = accept(x)
        if ok:
            cands = _at_depth(x, rows, cols, depth)
            target = cands[int(rng.integers(len(cands)))]
            cats = {(int(i) // cols, int(i) % cols): int(x[i]) for i in np.flatnonzero(x)}
            name = f"gibbs-{rows}x{cols}-n{len(cats)}-d{depth}-s{seed}"
            return ContextualGridSpec(rows, cols, _objects(model, cats, target), target, name,
                                      chain.sweeps, rejected)
    raise ValueError(f"no world with {objects} objects and a target at depth {depth} after "
                     f"{max_chains} chains of up to {max_sweeps} sweeps")


class ContextualGridRobot:
    """What the grid primitives drive: relocate, remove, replace, photograph, wait."""

    def __init__(self, world: ContextualGridWorld) -> None:
        self.world = world

    @property
    def held(self) -> str | None:
        return self.world.held.label if self.world.held else None

    def move(self, src: Cell, dst: Cell, duration: float) -> None:
        """Relocate the visible object at ``src`` to the visible free cell ``dst``."""
        self.world._relocate(src, dst)
        self.world.clock.advance(duration)

    def remove(self, src: Cell, duration: float) -> None:
        """Take the visible object at ``src`` into the second gripper."""
        self.world._remove(src)
        self.world.clock.advance(duration)

    def replace(self, dst: Cell, duration: float) -> None:
        """Put the held object on the visible free cell ``dst``."""
        self.world._replace(dst)
        self.world.clock.advance(duration)

    def photograph(self, label: str) -> ObjectImage:
        """The picture a categorizer is shown of a visible object."""
        return self.world._photograph(label)

    def wait_for_service(self, seconds: float, cost: float = 0.0) -> None:
        """Wait ``seconds`` of simulated time for an external service that charges ``cost``."""
        self.world.service_seconds += seconds
        self.world.service_cost += cost
        self.world.clock.advance(seconds)

    def halt(self) -> None:
        """Grid moves are instantaneous: there is never a motion to stop."""


class ContextualGridWorld(FrontViewGrid):
    """Ground truth of a contextual grid world plus the robot and the front camera
    (:class:`~bt_clutter.sim.grid_world.FrontViewGrid`)."""

    slot_metrics: ClassVar[Mapping[str, str]] = {
        "categorize": "categorize_actions", "relocate": "relocations", "remove": "removals",
        "replace": "replacements"}

    def __init__(self, spec: ContextualGridSpec, model: ContextModel | None = None) -> None:
        self.spec = spec
        self.model = model
        self.rows, self.cols = spec.rows, spec.cols
        self.clock = SimClock()
        self.robot = ContextualGridRobot(self)
        self.objects: dict[Cell, WorldObject] = dict(spec.objects)
        self.held: WorldObject | None = None
        self.seen = np.zeros((self.rows, self.cols), dtype=bool)
        self.counts = {"relocate": 0, "remove": 0, "replace": 0}
        self.photographs = 0
        self.service_seconds = 0.0
        self.service_cost = 0.0
        self._moved: list[tuple[Cell, Cell]] = []
        # every action the robot carried out, for tests and metrics (ground truth)
        self.history: list[tuple[Any, ...]] = []
        self._initial_depth = spec.depth(spec.target)
        self._target_found_after: int | None = None

    # -- sensing -------------------------------------------------------------
    def observe(self) -> ContextualView:
        cells, free = self._look()
        objs = {c: self.objects[c].label for c in cells if c in self.objects}
        if TARGET_LABEL in objs.values() and self._target_found_after is None:
            self._target_found_after = self.moves
        moved, self._moved = tuple(self._moved), []
        return ContextualView(self.rows, self.cols, free, objs, self.clock.now, moved,
                              self.held.label if self.held else None, TARGET_LABEL,
                              self.spec.target_category)

    # -- acting --------------------------------------------------------------
    def _check_source(self, src: Cell) -> None:
        if not self._inside(src):
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"cell outside the grid: {list(src)}")
        if src not in self.objects:
            raise PrimitiveFailure(FailureReason.EMPTY_GRASP, f"no object at {list(src)}")
        if src not in set(self.visible_cells()):
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"object at {list(src)} is occluded")

    def _check_destination(self, dst: Cell) -> None:
        if not self._inside(dst):
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"cell outside the grid: {list(dst)}")
        if dst in self.objects:
            raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {list(dst)} is occupied")
        if dst not in set(self.visible_cells()):
            raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {list(dst)} is occluded")

    def _relocate(self, src: Cell, dst: Cell) -> None:
        src, dst = (int(src[0]), int(src[1])), (int(dst[0]), int(dst[1]))
        self._check_source(src)
        self._check_destination(dst)
        self.objects[dst] = self.objects.pop(src)
        self.counts["relocate"] += 1
        self._moved.append((src, dst))
        self.history.append(("relocate", src, dst))

    def _remove(self, src: Cell) -> None:
        src = (int(src[0]), int(src[1]))
        if self.held is not None:
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"the second gripper already holds {self.held.label!r}")
        self._check_source(src)
        self.held = self.objects.pop(src)
        self.counts["remove"] += 1
        self.history.append(("remove", src))

    def _replace(self, dst: Cell) -> None:
        dst = (int(dst[0]), int(dst[1]))
        if self.held is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object is held")
        self._check_destination(dst)
        self.objects[dst] = self.held
        self.held = None
        self.counts["replace"] += 1
        self.history.append(("replace", dst))

    def _photograph(self, label: str) -> ObjectImage:
        visible = {self.objects[c].label: self.objects[c] for c in self.visible_cells()
                   if c in self.objects}
        if label not in visible:
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"object {label!r} is not visible")
        self.photographs += 1
        o = visible[label]
        self.history.append(("photograph", label))
        return ObjectImage(o.label, o.name, o.category)

    # -- ground truth --------------------------------------------------------
    @property
    def moves(self) -> int:
        return sum(self.counts.values())

    def target_cell(self) -> Cell | None:
        for cell, o in self.objects.items():
            if o.label == TARGET_LABEL:
                return cell
        return None

    def target_depth(self) -> int:
        """Depth of the target at the start (objects in front of it)."""
        return self._initial_depth

    def metrics(self) -> dict[str, Any]:
        return {
            "cells": self.rows * self.cols,
            "objects": len(self.spec.objects),
            "target_category": self.spec.target_category,
            "target_depth": self._initial_depth,
            "target_found": self._target_found_after is not None,
            "moves": self.moves,
            "relocations": self.counts["relocate"],
            "removals": self.counts["remove"],
            "replacements": self.counts["replace"],
            "photographs": self.photographs,
            "service_seconds": self.service_seconds,
            "service_cost": self.service_cost,
            "unknown_cells": int(np.count_nonzero(~self.seen)),
        }

    def image(self) -> np.ndarray:
        """RGB picture of the truth, back row at the top: category colours, target
        outlined in white, unseen cells darkened."""
        names = list(self.model.categories) if self.model else sorted(
            {o.category for o in self.spec.objects.values()})
        img = np.zeros((self.rows * CELL_PIXELS, self.cols * CELL_PIXELS, 3), dtype=np.uint8)
        for r in range(self.rows):
            for c in range(self.cols):
                o = self.objects.get((r, c))
                color: tuple[int, ...] = COLOR_FREE if o is None else CATEGORY_COLORS[
                    names.index(o.category) % len(CATEGORY_COLORS)]
                if not self.seen[r, c]:
                    color = tuple(int(v * 0.45) for v in color)
                y0, x0 = (self.rows - 1 - r) * CELL_PIXELS, c * CELL_PIXELS
                img[y0:y0 + CELL_PIXELS, x0:x0 + CELL_PIXELS] = color
                if o is not None and o.label == TARGET_LABEL:
                    img[y0:y0 + 3, x0:x0 + CELL_PIXELS] = 255
                    img[y0 + CELL_PIXELS - 3:y0 + CELL_PIXELS, x0:x0 + CELL_PIXELS] = 255
                    img[y0:y0 + CELL_PIXELS, x0:x0 + 3] = 255
                    img[y0:y0 + CELL_PIXELS, x0 + CELL_PIXELS - 3:x0 + CELL_PIXELS] = 255
        return img

    def blueprint(self) -> Any:
        from bt_clutter.sim.blueprints import contextual_grid_blueprint

        return contextual_grid_blueprint()

    def log_to(self, recorder: Any) -> None:
        if not getattr(recorder, "enabled", False):
            return
        recorder.image("world/truth", self.image())
        self._log_metrics(recorder)


def _check_contextual_params(params: Mapping[str, Any]) -> list[str]:
    """What :func:`sample_spec` would refuse, for the loader to report at load time:
    the counts, and whether the context's prior can produce the world at all."""
    from bt_clutter.cooccurrence.context_file import load_context

    rows, cols, objects, depth = params["rows"], params["cols"], params["objects"], params["depth"]
    if rows < 1 or cols < 1:
        return [f"a grid needs at least one row and column, got {rows}x{cols}"]
    if not 1 <= objects <= rows * cols:
        return [f"objects must be 1..{rows * cols} in a {rows}x{cols} grid, got {objects}"]
    if depth < 0:
        return [f"depth must be at least 0, got {depth}"]
    try:
        model = load_context(str(params["context"]))
    except (SourceFileError, ValueError):  # reported by the context parameter itself
        return []
    why = infeasible(model, rows, cols, objects, depth, label=repr(str(params["context"])))
    return [why] if why else []


@register_world("contextual_grid", params={
    "rows": Param(int, 4, doc="grid rows (depth seen from the front)"),
    "cols": Param(int, 5, doc="grid columns"),
    "objects": Param(int, 15, doc="number of objects (the Gibbs sample is conditioned on it)"),
    "depth": Param(int, 2, doc="target depth: objects in front of it at the start"),
    "context": ContextParam(str, "default", doc="context file of the world's prior (or a "
                            "shipped name: default, swapped)"),
}, doc="Thesis ch. 4 grid of categorized objects, sampled from the co-occurrence MRF.",
    # A contextual tree written for another world (`--world contextual_grid`) gets these.
    slots={"categorize": "categorize.oracle", "relocate": "grid.relocate",
           "remove": "contextual_grid.remove", "replace": "contextual_grid.replace",
           "push": "grid.relocate"})
def make_contextual_grid(scene: Any, seed: int, gui: bool = False, rows: int = 4, cols: int = 5,
                         objects: int = 15, depth: int = 2, context: str = "default",
                         **_: Any) -> ContextualGridWorld:
    """A world from a spec (``scene``) or sampled from ``context`` with ``seed``."""
    from bt_clutter.cooccurrence.context_file import load_context

    model = load_context(context)
    if isinstance(scene, ContextualGridSpec):
        return ContextualGridWorld(scene, model)
    if scene is not None and not isinstance(scene, str | Path):
        raise TypeError(f"contextual grid scene must be None or a spec, got {type(scene).__name__}")
    if scene is not None:
        raise ValueError("contextual grid worlds are sampled from their context; no scene files")
    return ContextualGridWorld(sample_spec(model, rows, cols, objects=objects, depth=depth,
                                           seed=seed), model)


make_contextual_grid.check_params = _check_contextual_params
