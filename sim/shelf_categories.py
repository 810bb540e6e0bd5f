"""Shelf scenes whose objects carry categories, sampled from the co-occurrence MRF (issue 13).

Contextual object search (thesis chapter 4) on the pybullet shelf of 3.4: the
shelf's front-view columns and depth rows (:class:`~bt_clutter.domain.front_cells.FrontCells`)
are the MRF's cells, and a scene is drawn by the *same* Gibbs sampler as the
contextual grid world (:func:`bt_clutter.sim.contextual_grid.sample_spec`:
each scene from its own seeded chain, conditioned on the object count and on
a hidden object at the target depth). Each sampled object becomes a physical
object of its category's look (:data:`bt_clutter.domain.category_looks.LOOKS`:
shape, size about the nominal one, one of two colours); the target — the
object the robot looks for — is the red 4 x 4 x 10 cm "salt shaker" of 3.4
(identified by perception by its colour and size) standing in its sampled
cell, and its sampled category is the task's ``c*``.

Objects in the front row stand in line near the shelf's front as the plain
shelf generator stands them; deeper rows stand at their cell centres with a
little jitter. A draw whose jitter leaves part of a hidden target in view, or
whose objects touch, is redrawn (same chain, new jitter).

:class:`ContextualShelfWorld` is the shelf world whose observation is a
:class:`~bt_clutter.beliefs.contextual_frame.ContextualFrame` (camera frame,
``c*`` and the robot's tray records) and whose metrics add what a contextual
search counts (moves, categorizations; the target's depth and category).

    >>> from bt_clutter.cooccurrence.context_file import default_context
    >>> scene = categorized_scene(default_context(), columns=4, rows=2, objects=6, depth=1, seed=2)
    >>> len(scene.objects), scene.target.kind, scene.generate["target_cell"][0]
    (6, 'salt_shaker', 1)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np

from bt_clutter.beliefs.contextual_frame import ContextualFrame
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.view import ObjectImage
from bt_clutter.domain.category_looks import SIZE_JITTER, look_of
from bt_clutter.domain.front_cells import FRONT_GAP, FrontCells
from bt_clutter.domain.shelf import CAMERA_EYE, FRONT_HAND, SHELF
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.sim.contextual_grid import ContextualGridSpec, sample_spec
from bt_clutter.sim.panda import PandaRobot
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import (
    CLEARANCE,
    JITTER,
    ShelfObjectSpec,
    ShelfScene,
    _fit,
    make_target,
    validate_objects,
    visible_points,
)

# The records the shelf's remove primitive keeps on the robot (bt_clutter.primitives.remove):
# what the robot put on its tray, which it knows without seeing it.
TRAY_ATTR = "shelf_tray"
FRONT_JITTER = 0.01
# Depth rows the Panda puts objects into (the world's reach_rows, at most this): the level
# hand's forearm meets the support's front edge deeper than the front row; the pitched
# front hand of issue 11b reaches the second row, the shelf search's one reach model
# (bt_clutter.geometry.shelf_moves) choosing the hand per move. A deeper row is searched by
# looking into it once the objects in front have moved.
REACH_ROWS = 2
# Placements drawn from the MRF before a scene gives up (see categorized_scene).
SCENE_REDRAWS = 10
BOX_YAW = 0.08  # boxes turn a little (a turned box is wider to the gripper)


def _object(category: str, name: str, rng: np.random.Generator, x: float, y: float,
            front: bool, layout: Any) -> ShelfObjectSpec:
    look = look_of(category)
    sx, sy, sz = (float(v) for v in np.asarray(look.size) + rng.uniform(-SIZE_JITTER, SIZE_JITTER, 3))
    size = (sx, sx, sz) if look.shape == "cylinder" else (sx, sy, sz)
    color = look.colors[int(rng.integers(2))]
    yaw = float(rng.uniform(-BOX_YAW, BOX_YAW)) if look.shape == "box" else 0.0
    if front:  # in line near the front of the shelf, as on a stocked shelf
        x = layout.front_x + FRONT_GAP + size[0] / 2.0 + float(rng.uniform(0.0, FRONT_JITTER))
        y += float(rng.uniform(-JITTER, JITTER))
    else:
        x += float(rng.uniform(-JITTER, JITTER))
        y += float(rng.uniform(-JITTER, JITTER))
    return ShelfObjectSpec(name, look.shape, size, color, x, y, yaw, category, False, look.mass)


def scene_from_spec(spec: ContextualGridSpec, seed: int, cells: FrontCells | None = None,
                    attempts: int = 50, name: str | None = None) -> ShelfScene:
    """Physical objects for a sampled (or hand-built) cell placement (see the module doc)."""
    cells = cells or FrontCells(spec.cols, spec.rows)
    if (cells.rows, cells.columns) != (spec.rows, spec.cols):
        raise ValueError(f"a {spec.rows}x{spec.cols} placement on {cells.rows}x{cells.columns} cells")
    rng = np.random.default_rng([seed, 13])
    centers = cells.centers()
    for _ in range(attempts):
        objects: list[ShelfObjectSpec] = []
        for (r, c), o in sorted(spec.objects.items()):
            x, y = centers[r, c]
            if (r, c) == spec.target:
                jx, jy = rng.uniform(-JITTER, JITTER, 2)
                t = make_target(float(x + jx), float(y + jy), float(rng.uniform(-math.pi / 4, math.pi / 4)))
                objects.append(replace(t, category=o.category))
            else:
                objects.append(_object(o.category, o.name, rng, float(x), float(y), r == 0, SHELF))
        objects = [_fit(o, SHELF) for o in objects]
        ti = next(i for i, o in enumerate(objects) if o.target)
        if validate_objects(objects, SHELF, clearance=CLEARANCE):
            continue
        if spec.depth(spec.target) > 0 and visible_points(objects, ti, CAMERA_EYE) > 0:
            continue
        generate = {"rows": spec.rows, "columns": spec.cols, "objects": len(objects),
                    "depth": spec.depth(spec.target), "seed": seed,
                    "target_cell": list(spec.target), "target_category": spec.target_category,
                    "cells": {f"{r},{c}": o.category for (r, c), o in sorted(spec.objects.items())}}
        return ShelfScene(objects, name=name or spec.name.replace("gibbs", "shelf-gibbs"),
                          generate=generate)
    raise ValueError(f"could not stand the objects of {spec.name} on the shelf in {attempts} tries")


def categorized_scene(model: ContextModel, *, columns: int = 4, rows: int = 2, objects: int = 6,
                      depth: int = 1, seed: int = 0) -> ShelfScene:
    """A shelf scene from the MRF: ``objects`` objects (the target included) in
    ``columns`` x ``rows`` cells, the target at ``depth``."""
    if objects > columns * rows:
        raise ValueError(f"{objects} objects do not fit in {columns} x {rows} cells")
    # A placement whose objects cannot stand physically (they collide in their cells, or
    # the target shows past the object in front) is redrawn from the MRF with a seed
    # derived from ``seed``: rejection sampling, deterministic, and scenes that stand at
    # the first draw keep it.
    last: ValueError | None = None
    for redraw in range(SCENE_REDRAWS):
        draw = seed if redraw == 0 else int(
            np.random.SeedSequence([seed, redraw]).generate_state(1)[0])
        spec = sample_spec(model, rows, columns, objects=objects, depth=depth, seed=draw)
        try:
            return scene_from_spec(spec, draw, FrontCells(columns, rows))
        except ValueError as exc:
            last = exc
    raise ValueError(f"{last} (and in {SCENE_REDRAWS - 1} redrawn placements)")


def scene_cells(scene: ShelfScene) -> dict[tuple[int, int], str]:
    """Cell -> category of a categorized scene (ground truth, for metrics and tests)."""
    cells = (scene.generate or {}).get("cells", {})
    return {tuple(int(v) for v in k.split(",")): cat for k, cat in cells.items()}  # type: ignore[misc]


class ContextualShelfRobot(PandaRobot):
    """The Panda of a contextual search: it can also show an object's picture to an
    external categorizer and wait for the answer (``categorize.cloud`` on the shelf)."""

    world: ContextualShelfWorld | None = None

    def photograph(self, label: str, at: Sequence[float] | None = None) -> ObjectImage:
        """The picture of the object standing at ``at`` (x, y: where perception saw it),
        as crowd workers are shown it: they see what it is (the simulator's truth)."""
        if self.world is None or at is None:
            raise PrimitiveFailure(FailureReason.ERROR, f"no picture of {label!r}: where is it?")
        specs = [o for o, w in zip(self.world.truth_objects(), self.world.truth_where(), strict=True)
                 if w == "shelf"]
        o = min(specs, key=lambda o: float(np.hypot(o.x - at[0], o.y - at[1])))
        if float(np.hypot(o.x - at[0], o.y - at[1])) > 0.05:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"nothing to photograph at {list(at)}")
        self.world.photographs += 1
        return ObjectImage(label, f"{o.color} {o.kind}", o.category)

    def wait_for_service(self, seconds: float, cost: float = 0.0) -> None:
        """Wait for an external service: the arm holds still at home and nothing on the
        shelf moves, so the clock skips ahead without stepping the physics (minutes of
        crowd latency would otherwise cost minutes of simulation)."""
        if self.world is not None:
            self.world.service_seconds += seconds
            self.world.service_cost += cost
            self.world.clock.advance(seconds)


class ContextualShelfWorld(ShelfWorld):
    """The shelf world of a contextual search (see the module docstring)."""

    robot_class: ClassVar[type[PandaRobot]] = ContextualShelfRobot

    def blueprint(self) -> Any:
        from bt_clutter.sim.blueprints import shelf_blueprint

        return shelf_blueprint(contextual=True)

    slot_metrics: ClassVar[Mapping[str, str]] = {
        "categorize": "categorize_actions", "relocate": "relocations", "push": "pushes",
        "remove": "removals", "replace": "replacements"}

    def __init__(self, scene: ShelfScene, *, target_category: str, seed: int = 0,
                 gui: bool = False, settle_time: float = 0.3, depth_noise: str = "none",
                 reach_rows: int = REACH_ROWS) -> None:
        if not 1 <= reach_rows <= REACH_ROWS:
            raise ValueError(f"reach_rows={reach_rows}: the Panda puts objects into 1 to "
                             f"{REACH_ROWS} depth rows")
        self.reach_rows = reach_rows
        self.photographs = 0
        self.service_seconds = 0.0
        self.service_cost = 0.0
        super().__init__(scene, seed=seed, gui=gui, settle_time=settle_time,
                         depth_noise=depth_noise)
        if isinstance(self.robot, ContextualShelfRobot):
            self.robot.world = self
        self.target_category = target_category
        self.scene_name = scene.name
        self._found_after: int | None = None
        self.observations = 0

    def observe(self) -> ContextualFrame:  # type: ignore[override]
        frame = super().observe()
        self.observations += 1
        tray = getattr(self.robot, TRAY_ATTR, None) or {}
        held = tuple(dict(r) for _, r in sorted(tray.items()) if "label" in r)
        g = self.scene.generate or {}
        columns, rows = int(g.get("columns", 4)), int(g.get("rows", 2))
        return ContextualFrame(frame, self.target_category, columns, rows, self.reach_rows,
                               self.level_rows(FrontCells(columns, rows, self.layout)), held)

    def level_rows(self, cells: FrontCells) -> int:
        """The rows whose objects the level hand grasps, from the robot's reach model
        (:meth:`front_reach`; on the standard shelf the front row only: the level hand
        grasps 0.57 m deep at most, the second row starts at 0.60 m)."""
        fronts = [cells.row_band(r)[0] for r in range(cells.rows)]
        return self.front_reach().rows_grasped(fronts, FRONT_HAND)

    def metrics(self) -> dict[str, Any]:
        m = super().metrics()
        g = self.scene.generate or {}
        m.update({"target_category": self.target_category, "target_depth": g.get("depth"),
                  "cells": int(g.get("rows", 0)) * int(g.get("columns", 0)),
                  "photographs": self.photographs, "service_seconds": self.service_seconds,
                  "service_cost": self.service_cost})
        return m


def make_contextual_shelf(scene: Any, seed: int, gui: bool = False, *, context: str = "default",
                          columns: int = 4, rows: int = 2, objects: int = 6, depth: int = 1,
                          reach_rows: int = REACH_ROWS, settle_time: float = 0.3,
                          depth_noise: str = "none") -> ContextualShelfWorld:
    """A categorized shelf: ``scene`` (a ShelfScene with categories, or a placement spec),
    else sampled from ``context`` with ``seed``."""
    from bt_clutter.cooccurrence.context_file import load_context

    if isinstance(scene, ContextualGridSpec):
        scene = scene_from_spec(scene, seed)
    if scene is None:
        scene = categorized_scene(load_context(context), columns=columns, rows=rows,
                                  objects=objects, depth=depth, seed=seed)
    if not isinstance(scene, ShelfScene):
        raise TypeError(f"a contextual shelf scene is None, a ShelfScene or a ContextualGridSpec, "
                        f"not {type(scene).__name__}")
    target = scene.target
    category = target.category or (scene.generate or {}).get("target_category", "")
    if not category:
        raise ValueError("the scene's target has no category: a contextual search needs c*")
    return ContextualShelfWorld(scene, target_category=category, seed=seed, gui=gui,
                                settle_time=settle_time, depth_noise=depth_noise,
                                reach_rows=reach_rows)
