"""The grid world of thesis section 3.2: objects in a grid, seen from the front.

A ``rows x cols`` grid holds at most one object per cell. The camera looks
along the columns from row 0 (the front): in each column it sees the cells up
to and including the first object (:meth:`GridWorld.observe`). The robot
(:class:`GridRobot`) moves a visible object to a visible free cell; objects
are never removed. Each move takes a fixed simulated duration on the world's
:class:`~bt_clutter.clock.SimClock`.

The world is the ground truth: it knows every object and which cells have ever
been seen, and reports them in :meth:`GridWorld.metrics` only.

    >>> w = make_grid(None, seed=3, rows=3, cols=4, objects=6)
    >>> view = w.observe()
    >>> len(view.objects) <= 4
    True
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from bt_clutter.beliefs.grid import GridView
from bt_clutter.clock import SimClock
from bt_clutter.params import Param
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.registry import register_world
from bt_clutter.sim.grid_file import MAX_SIDE, GridSpec, load_grid_file

Cell = tuple[int, int]
TARGET_LABEL = "target"

# RGB colours of the world image (world/grid) and belief image (world/belief).
COLOR_FREE = (235, 235, 235)
COLOR_OBJECT = (70, 110, 200)
COLOR_TARGET = (220, 50, 50)
COLOR_UNSEEN = (40, 40, 40)
CELL_PIXELS = 24
# Cells never seen are drawn at this fraction of their colour.
UNSEEN_SHADE = 0.45


def generate_grid(rows: int, cols: int, objects: int, seed: int, target: bool = False) -> GridSpec:
    """A uniformly random placement of ``objects`` objects (seeded)."""
    if not (1 <= rows <= MAX_SIDE and 1 <= cols <= MAX_SIDE):
        raise ValueError(f"grid size must be 1..{MAX_SIDE} per side, got {rows}x{cols}")
    if not 0 <= objects <= rows * cols:
        raise ValueError(f"cannot place {objects} objects in a {rows}x{cols} grid")
    if target and objects < 1:
        raise ValueError("a target needs at least one object")
    rng = np.random.default_rng(seed)
    picks = rng.choice(rows * cols, size=objects, replace=False)
    cells = [divmod(int(i), cols) for i in picks]
    tgt = cells[int(rng.integers(len(cells)))] if target else None
    return GridSpec(rows, cols, tuple(sorted(cells)), tgt, f"random-{rows}x{cols}-{objects}-s{seed}")


class GridRobot:
    """What the relocate primitive drives: moves one visible object at a time."""

    def __init__(self, world: GridWorld) -> None:
        self.world = world

    def move(self, src: Cell, dst: Cell, duration: float) -> None:
        """Move the object at ``src`` to ``dst``; raise PrimitiveFailure when impossible."""
        self.world._move(src, dst)
        self.world.clock.advance(duration)

    def halt(self) -> None:
        """A grid move is instantaneous: there is never a motion to stop."""


class FrontViewGrid:
    """A ``rows x cols`` grid seen from the front (row 0): per column, the cells up to
    and including the first object. What the grid worlds (this one and
    :class:`bt_clutter.sim.contextual_grid.ContextualGridWorld`) share."""

    rows: int
    cols: int
    objects: Mapping[Cell, Any]
    seen: np.ndarray  # (rows, cols) bool: cells ever seen
    clock: SimClock

    def visible_cells(self) -> list[Cell]:
        """Cells the camera sees now: per column, up to and including the first object."""
        out = []
        for c in range(self.cols):
            for r in range(self.rows):
                out.append((r, c))
                if (r, c) in self.objects:
                    break
        return out

    def _look(self) -> tuple[list[Cell], frozenset[Cell]]:
        """The visible cells (now marked seen) and the free ones among them."""
        cells = self.visible_cells()
        for cell in cells:
            self.seen[cell] = True
        return cells, frozenset(c for c in cells if c not in self.objects)

    def _inside(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.rows and 0 <= cell[1] < self.cols

    def metrics(self) -> dict[str, Any]:
        raise NotImplementedError

    def _log_metrics(self, recorder: Any) -> None:
        for k, v in self.metrics().items():
            if isinstance(v, bool | int | float):
                recorder.scalar(f"metrics/{k}", float(v))

    def idle(self, seconds: float) -> None:
        """Nothing moves in a grid by itself: only the clock advances."""
        self.clock.advance(seconds)

    def close(self) -> None:
        pass


class GridWorld(FrontViewGrid):
    """Ground truth of a grid world plus the robot and the front camera."""

    slot_metrics: ClassVar[Mapping[str, str]] = {"relocate": "relocations"}

    def __init__(self, spec: GridSpec) -> None:
        self.spec = spec
        self.rows, self.cols = spec.rows, spec.cols
        self.clock = SimClock()
        self.robot = GridRobot(self)
        self.objects: dict[Cell, str] = {}
        for i, cell in enumerate(spec.objects):
            self.objects[cell] = TARGET_LABEL if cell == spec.target else f"obj{i}"
        self.seen = np.zeros((self.rows, self.cols), dtype=bool)
        self.actions = 0
        self.moves: list[tuple[Cell, Cell]] = []
        self._unreported = 0  # moves not yet reported in a view

    # -- sensing -------------------------------------------------------------
    def observe(self) -> GridView:
        cells, free = self._look()
        objs = {c: self.objects[c] for c in cells if c in self.objects}
        moved = tuple(self.moves[len(self.moves) - self._unreported:]) if self._unreported else ()
        self._unreported = 0
        return GridView(self.rows, self.cols, free, objs, self.clock.now, moved)

    # -- acting --------------------------------------------------------------
    def _move(self, src: Cell, dst: Cell) -> None:
        src, dst = (int(src[0]), int(src[1])), (int(dst[0]), int(dst[1]))
        if not (self._inside(src) and self._inside(dst)):
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"cell outside the grid: {src}->{dst}")
        visible = set(self.visible_cells())
        if src not in self.objects:
            raise PrimitiveFailure(FailureReason.EMPTY_GRASP, f"no object at {src}")
        if src not in visible:
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"object at {src} is occluded")
        if dst in self.objects:
            raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {dst} is occupied")
        if dst not in visible:
            raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {dst} is occluded")
        self.objects[dst] = self.objects.pop(src)
        self.actions += 1
        self.moves.append((src, dst))
        self._unreported += 1

    # -- for the run summary, the progress line and the viewer ---------------
    @property
    def scene_name(self) -> str:
        return self.spec.name

    def progress(self) -> str:
        known = int(np.count_nonzero(self.seen))
        return f"cells known {known}/{self.rows * self.cols}, moves {self.actions}"

    def blueprint(self) -> Any:
        from bt_clutter.sim.blueprints import grid_blueprint

        return grid_blueprint(self.rows, self.cols)

    # -- ground truth --------------------------------------------------------
    def target_cell(self) -> Cell | None:
        for cell, label in self.objects.items():
            if label == TARGET_LABEL:
                return cell
        return None

    def metrics(self) -> dict[str, Any]:
        unknown = int(np.count_nonzero(~self.seen))
        tgt = self.target_cell()
        return {
            "cells": self.rows * self.cols,
            "objects": len(self.objects),
            "unknown_cells": unknown,
            "explored": unknown == 0,
            "actions": self.actions,
            "target_found": bool(tgt is not None and self.seen[tgt]),
        }

    def image(self) -> np.ndarray:
        """RGB picture of the truth, back row at the top; unseen cells darkened."""
        img = np.zeros((self.rows, self.cols, 3), dtype=np.uint8)
        for r in range(self.rows):
            for c in range(self.cols):
                label = self.objects.get((r, c))
                color: tuple[int, ...] = (COLOR_TARGET if label == TARGET_LABEL
                                          else COLOR_OBJECT if label else COLOR_FREE)
                if not self.seen[r, c]:
                    color = tuple(int(v * UNSEEN_SHADE) for v in color)
                img[self.rows - 1 - r, c] = color
        return np.kron(img, np.ones((CELL_PIXELS, CELL_PIXELS, 1), dtype=np.uint8))

    def log_to(self, recorder: Any) -> None:
        if not getattr(recorder, "enabled", False):
            return
        recorder.image("world/grid/image", self.image())
        cells = sorted(self.objects)
        if cells:
            recorder.boxes(
                "world/grid/objects",
                centers=[(c, r, 0.5) for r, c in cells],
                half_sizes=[(0.4, 0.4, 0.5)] * len(cells),
                labels=[self.objects[cell] for cell in cells],
                colors=[COLOR_TARGET if self.objects[cell] == TARGET_LABEL else COLOR_OBJECT
                        for cell in cells],
                solid=True,
            )
        seen = np.argwhere(self.seen)
        unseen = np.argwhere(~self.seen)
        recorder.boxes(
            "world/grid/cells",
            centers=[(c, r, 0.0) for r, c in seen] + [(c, r, 0.0) for r, c in unseen],
            half_sizes=[(0.48, 0.48, 0.01)] * (len(seen) + len(unseen)),
            colors=[COLOR_FREE] * len(seen) + [COLOR_UNSEEN] * len(unseen),
        )
        self._log_metrics(recorder)


def _spec_from(scene: Any, seed: int, rows: int, cols: int, objects: int,
               target: bool) -> GridSpec:
    if scene is None:
        return generate_grid(rows, cols, objects, seed, target)
    if isinstance(scene, GridSpec):
        return scene
    if isinstance(scene, str | Path):
        return load_grid_file(scene)
    if isinstance(scene, Mapping):
        import yaml

        from bt_clutter.sim.grid_file import loads_grid

        return loads_grid(yaml.safe_dump(dict(scene)), "<scene>")
    raise TypeError(f"grid scene must be None, a file path or a GridSpec, got {type(scene).__name__}")


@register_world("grid", params={
    "rows": Param(int, 3, doc="grid rows (depth seen from the front)", minimum=1, maximum=MAX_SIDE),
    "cols": Param(int, 4, doc="grid columns", minimum=1, maximum=MAX_SIDE),
    "objects": Param(int, 6, doc="number of objects placed at random", minimum=0),
    "target": Param(bool, False, doc="mark one random object as the search target"),
}, doc="Thesis 3.2 grid world seen from the front (seeded generator or a world file).")
def make_grid(scene: Any, seed: int, gui: bool = False, rows: int = 3, cols: int = 4,
              objects: int = 6, target: bool = False, **_: Any) -> GridWorld:
    """A grid world from a file / description (``scene``) or generated from ``seed``."""
    return GridWorld(_spec_from(scene, seed, rows, cols, objects, target))


def _check_grid_params(params: Mapping[str, Any]) -> list[str]:
    """What :func:`generate_grid` would reject, for the loader to report at load time."""
    rows, cols, objects = params["rows"], params["cols"], params["objects"]
    if objects > rows * cols:
        return [f"cannot place {objects} objects in a {rows}x{cols} grid (at most {rows * cols})"]
    if params.get("target") and objects < 1:
        return ["a target needs at least one object"]
    return []


make_grid.check_params = _check_grid_params
