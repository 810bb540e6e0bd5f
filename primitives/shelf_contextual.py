"""The contextual search's slots on the shelf: ``shelf.relocate``, ``shelf.remove``, ``shelf.replace``.

``trees/contextual_search.yaml`` names its actions by MRF cell (``[row, col]``,
issue 10); on the shelf a cell is a place on the support
(:class:`~bt_clutter.domain.front_cells.FrontCells`). These primitives turn a
cell action into the shelf primitives' moves on the
:class:`~bt_clutter.perception.shelf_contextual.ContextualShelfBelief` and run
those (the physical motions, reach checks and failure reasons are the shelf's:
``panda.relocate``, ``panda.remove``, ``panda.replace``):

* ``shelf.relocate`` ``[[r, c], [r2, c2]]`` — the perceived object in cell
  ``[r, c]`` is picked from the front and placed at the known-free place of
  cell ``[r2, c2]`` nearest its preferred spot (front row: in line near the
  shelf's front; deeper rows: the cell's centre) from which the hand's path
  meets nothing (``blocked`` when the cell has none);
* ``shelf.remove`` ``[r, c]`` — the object goes to the holding tray; the
  tray record carries the object's label, so that the next observation knows
  which object the robot holds;
* ``shelf.replace`` ``[r, c]`` — the held object comes back from the tray to
  a known-free place of the cell.

Everything is planned on the belief (perception output); nothing reads the simulator.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.front_cells import FRONT_GAP
from bt_clutter.domain.shelf_belief import Move, ObjectBox
from bt_clutter.params import Param
from bt_clutter.perception.shelf_contextual import ContextualShelfBelief
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.primitives._search import check_visible_free, check_visible_object, parse_cell
from bt_clutter.primitives.relocate import PARAMS, Relocate
from bt_clutter.primitives.remove import Remove, free_place
from bt_clutter.primitives.replace import Replace
from bt_clutter.registry import register_primitive

Cell = tuple[int, int]
# Place an object in the front row this far behind the line the generator stands objects on.
FRONT_SETBACK = 0.005


def require_contextual_shelf(belief: Any, what: str) -> ContextualShelfBelief:
    if not isinstance(belief, ContextualShelfBelief):
        raise PrimitiveFailure(FailureReason.ERROR, f"{what} needs the contextual shelf belief "
                               "(observe with pipeline: contextual on the shelf world)")
    return belief


def object_at(belief: ContextualShelfBelief, target: Any) -> tuple[str, ObjectBox]:
    """The label and perceived box of the visible object in cell ``target``."""
    label = check_visible_object(belief.state, parse_cell(target))
    box = belief.boxes.get(label)
    if box is None:
        raise PrimitiveFailure(FailureReason.NO_TARGET, f"object {label} is not in view now")
    return label, box


def place_in_cell(belief: ContextualShelfBelief, cell: Cell, size: np.ndarray) -> np.ndarray:
    """The known-free place of ``cell`` nearest its preferred spot for a footprint of
    ``size`` (x, y), reachable from the front without meeting a perceived object."""
    check_visible_free(belief.state, cell)
    x, y = belief.cells.center(*cell)
    if cell[0] == 0:
        x = belief.cells.layout.front_x + FRONT_GAP + float(size[0]) / 2.0 + FRONT_SETBACK
    spot = free_place(belief.shelf, np.asarray(size, dtype=float), np.array([x, y]))
    if belief.cells.cell_of(float(spot[0]), float(spot[1])) != tuple(cell):
        raise PrimitiveFailure(FailureReason.BLOCKED,
                               f"no known-free place for the object in cell {list(cell)}")
    return spot


def _size(belief: ContextualShelfBelief, box: ObjectBox) -> np.ndarray:
    size = box.hi - box.lo
    size[2] = box.hi[2] - belief.shelf.support_z
    return size


@register_primitive("shelf.relocate",
                    doc="Move the shelf object of one MRF cell to a free place of another.")
class ShelfRelocate(ArmPrimitive):
    params: ClassVar[dict[str, Param]] = PARAMS

    def __init__(self) -> None:
        self.inner = Relocate()

    def plan(self, belief: Any, target: Any, **params: Any) -> Plan:
        b = require_contextual_shelf(belief, "shelf.relocate")
        try:
            src, dst = target
        except (TypeError, ValueError):
            raise PrimitiveFailure(FailureReason.NO_TARGET,
                                   f"expected [[row, col], [row, col]], got {target!r}") from None
        label, box = object_at(b, src)
        dst_cell = parse_cell(dst)
        spot = place_in_cell(b, dst_cell, _size(b, box))
        shift = np.array([spot[0] - box.center[0], spot[1] - box.center[1], 0.0])
        move = Move(box.id, "pick", tuple(box.lo), tuple(box.hi), tuple(box.lo + shift),
                    tuple(box.hi + shift))
        plan = self.inner.plan(b.shelf, move, **params)
        plan.data["label"] = label
        plan.data["cells"] = [list(parse_cell(src)), list(dst_cell)]
        return plan

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        outcome = yield from self.inner.execute(robot, plan)
        return {**outcome, "label": plan.data["label"], "cells": plan.data["cells"]}


@register_primitive("shelf.remove", doc="Take the shelf object of one MRF cell to the holding tray.")
class ShelfRemove(ArmPrimitive):
    params: ClassVar[dict[str, Param]] = PARAMS

    def __init__(self) -> None:
        self.inner = Remove()

    def plan(self, belief: Any, target: Any, **params: Any) -> Plan:
        b = require_contextual_shelf(belief, "shelf.remove")
        label, box = object_at(b, target)
        if b.state.held is not None:
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"the robot already holds {b.state.held!r} on its tray")
        plan = self.inner.plan(b.shelf, box.id, **params)
        plan.data["label"] = label
        return plan

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        record = yield from self.inner.execute(robot, plan)
        record["label"] = plan.data["label"]  # the tray's record: the robot knows what it holds
        return record


@register_primitive("shelf.replace",
                    doc="Put the held object back from the tray onto a free place of an MRF cell.")
class ShelfReplace(ArmPrimitive):
    params: ClassVar[dict[str, Param]] = PARAMS

    def __init__(self) -> None:
        self.inner = Replace()

    def plan(self, belief: Any, target: Any, **params: Any) -> Plan:
        b = require_contextual_shelf(belief, "shelf.replace")
        held = b.state.held
        record = b.held.get(held) if held is not None else None
        if record is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object is held on the tray")
        cell = parse_cell(target)
        spot = place_in_cell(b, cell, np.asarray(record["size"], dtype=float))
        plan = self.inner.plan(b.shelf, {**record, "destination": [float(spot[0]), float(spot[1])]},
                               **params)
        plan.data["label"] = held
        return plan

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        outcome = yield from self.inner.execute(robot, plan)
        return {**outcome, "label": plan.data["label"]}

