"""The contextual search's slots on the shelf: ``shelf_contextual.relocate``, ``.remove``, ``.replace``.

``trees/contextual_search.yaml`` names its actions by MRF cell (``[row, col]``,
issue 10); on the shelf a cell is a place on the support
(:class:`~bt_clutter.domain.front_cells.FrontCells`). These primitives turn a
cell action into the shelf primitives' moves on the
:class:`~bt_clutter.beliefs.contextual_shelf.ContextualShelfBelief` and run
those (the physical motions, reach checks and failure reasons are the shelf
search's: ``shelf_search.relocate``, ``shelf_search.remove``, ``shelf_search.replace``):

* ``shelf_contextual.relocate`` ``[[r, c], [r2, c2]]`` — the perceived object in cell
  ``[r, c]`` is picked from the front and placed at the known-free place of
  cell ``[r2, c2]`` nearest its preferred spot (front row: in line near the
  shelf's front; deeper rows: the cell's centre) from which the hand's path
  meets nothing (``blocked`` when the cell has none), preferring places that leave
  every other object a hand to take it with (:func:`keeps_grasp_paths`);
* ``shelf_contextual.remove`` ``[r, c]`` — the object goes to the holding tray; the
  tray record carries the object's label, so that the next observation knows
  which object the robot holds;
* ``shelf_contextual.replace`` ``[r, c]`` — the held object comes back from the tray to
  a known-free place of the cell;
* ``shelf_contextual.push`` ``[[r, c], [r2, c2]]`` — the relocate's fallback for an
  object the gripper cannot hold (``blocked``: too wide): the object in cell ``[r, c]`` is
  pushed sideways with the edge-on hand towards cell ``[r2, c2]``, as far as known-free
  space allows (``shelf_search.push``'s fallback push). It refuses (``blocked``) an
  object narrow enough to grasp: pushed, the tall narrow objects of a crowded shelf
  topple.

Everything is planned on the belief (perception output); nothing reads the simulator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np

from bt_clutter.beliefs.contextual_shelf import ContextualShelfBelief
from bt_clutter.beliefs.search_state import CellStatus
from bt_clutter.beliefs.shelf import Move, ObjectBox
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.front_cells import FRONT_GAP
from bt_clutter.domain.shelf import FrontHand
from bt_clutter.geometry.shelf import FreeMap, rects_overlap
from bt_clutter.geometry.shelf_moves import HANDS, collisions, pick_rects, place_rects
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.primitives._pick_place import PickPlaceParams, max_width
from bt_clutter.primitives._search import check_visible_free, check_visible_object, parse_cell
from bt_clutter.primitives.push import Push, PushParams
from bt_clutter.primitives.relocate import Relocate
from bt_clutter.primitives.remove import Remove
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


def place_in_cell(belief: ContextualShelfBelief, cell: Cell, size: np.ndarray,
                  clearance: float = 0.006, step: float = 0.005,
                  moving: ObjectBox | None = None) -> np.ndarray:
    """The place in ``cell`` (its footprint's centre) nearest the cell's preferred spot
    (front row: in line near the shelf's front; deeper: the cell's centre) for a
    footprint of ``size`` (x, y) that is known free in the voxel belief and that the
    hand reaches from the front without meeting a perceived object (searched on a
    ``step`` lattice; ``moving``: the object carried there, not an obstacle);
    ``blocked`` when the cell has none.

    The hand's path, reaching for the object and placing it, is checked by the shelf
    search's one move model (:func:`~bt_clutter.geometry.shelf_moves.pick_rects`,
    :func:`~bt_clutter.geometry.shelf_moves.place_rects`) for the level and the pitched
    hand: which of them the arm takes is settled by its inverse kinematics when it moves
    (level where it reaches, else pitched; deeper rows need the pitched one), so a place
    both hands make is preferred, then one the level hand makes. Among those, a place that
    leaves every other object a hand to take it with comes first
    (:func:`keeps_grasp_paths`)."""
    check_visible_free(belief.state, cell)
    shelf, cells = belief.shelf, belief.cells
    if shelf.voxels is None:
        raise PrimitiveFailure(FailureReason.BLOCKED, "no voxel belief to find free space in")
    half = np.asarray(size[:2], dtype=float) / 2.0
    x0, x1 = cells.row_band(cell[0])
    x_pref, y_pref = cells.center(*cell)
    if cell[0] == 0:
        x_pref = cells.layout.front_x + FRONT_GAP + half[0] + FRONT_SETBACK
    # Footprint centres in the cell (the footprint may reach past the cell's band: a deep
    # object still stands in the cell its centre is in); inside the planning box.
    lo_x = max(x0, float(shelf.box_lo[0]) + half[0] + clearance)
    xs = np.arange(lo_x, x1, step)
    cands = []
    for x in xs:
        y0, y1 = cells.column_span(cell[1], float(x))
        for y in np.arange(y0 + half[1] * 0.5, y1 - half[1] * 0.5 + 1e-9, step):
            cands.append((float(x), float(y)))
    if not cands:
        raise PrimitiveFailure(FailureReason.BLOCKED, f"the object does not fit in cell {list(cell)}")
    pts = np.array(cands)
    pts = pts[np.argsort(np.hypot(pts[:, 0] - x_pref, pts[:, 1] - y_pref), kind="stable")]
    rects = np.stack([pts[:, 0] - half[0] - clearance, pts[:, 1] - half[1] - clearance,
                      pts[:, 0] + half[0] + clearance, pts[:, 1] + half[1] + clearance], axis=1)
    ok = FreeMap(shelf.voxels).free(rects)
    others = [o for o in shelf.objects if moving is None or o.id != moving.id]
    olo = np.array([o.lo for o in others]).reshape(-1, 3)
    ohi = np.array([o.hi for o in others]).reshape(-1, 3)
    keeps = keeps_grasp_paths(belief, cell, others, rects)
    # One hand makes the whole move (the arm picks it by inverse kinematics, level where it
    # reaches): a hand whose reach for the object meets another object cannot place it.
    pick_clear = [moving is None or not any(collisions(pick_rects(hand, moving.lo, moving.hi),
                                                       olo, ohi)) for hand in HANDS]
    height = float(size[2]) if len(size) > 2 else 0.1
    # Best first: every other object stays takeable, and both hands can make the move;
    # then the level hand alone (the arm's first choice); then the same without the grasp
    # paths (see keeps_grasp_paths); last, the pitched hand alone. A move to or from a
    # deeper row is the pitched hand's.
    both, level, pitched = (True, True), (True, False), (False, True)
    ranks = [(True, both), (True, level), (False, both), (False, level), (True, pitched),
             (False, pitched)]
    if deep_move(belief, cell, moving):  # only the pitched hand reaches
        ranks = [(True, both), (True, pitched), (False, both), (False, pitched)]
    best: dict[tuple[bool, tuple[bool, bool]], np.ndarray] = {}
    for (x, y), good, kept in zip(pts, ok, keeps, strict=True):
        if not good:
            continue
        lo = np.array([x - half[0], y - half[1], shelf.support_z])
        hi = np.array([x + half[0], y + half[1], shelf.support_z + height])
        clear = tuple(hand_clear and not any(collisions(place_rects(hand, lo, hi), olo, ohi))
                      for hand, hand_clear in zip(HANDS, pick_clear, strict=True))
        rank = (bool(kept), (bool(clear[0]), bool(clear[1])))
        if rank == ranks[0]:
            return np.array([x, y])
        if rank in ranks:
            best.setdefault(rank, np.array([x, y]))
    for rank in ranks:
        if rank in best:
            return best[rank]
    if moving is not None and deep_move(belief, cell, moving) and not pick_clear[1]:
        # What the arm would say when it set off: a refusal of this move, not of the cell.
        raise PrimitiveFailure(FailureReason.COLLISION,
                               f"only the pitched hand reaches cell {list(cell)} or the "
                               "object, and its path to the object would hit another object")
    raise PrimitiveFailure(FailureReason.BLOCKED,
                           f"no known-free place in cell {list(cell)} the hand can reach")


def deep_move(belief: ContextualShelfBelief, cell: Cell, moving: ObjectBox | None) -> bool:
    """Whether a move into ``cell`` (of ``moving``, from where it stands) reaches past the
    rows the level hand grasps from (``belief.level_rows``, from the robot's reach model),
    so that the pitched hand makes it."""
    if cell[0] >= belief.level_rows:
        return True
    if moving is None:
        return False
    row = belief.cells.cell_of(float(moving.center[0]), float(moving.center[1]))[0]
    return row >= belief.level_rows


def hands_for_row(belief: ContextualShelfBelief, row: int) -> tuple[FrontHand, ...]:
    """The hands that take an object from ``row``: the level hand only in its rows."""
    return HANDS if row < belief.level_rows else HANDS[1:]


def keeps_grasp_paths(belief: ContextualShelfBelief, cell: Cell, others: list[ObjectBox],
                      rects: np.ndarray) -> np.ndarray:
    """Per footprint ``rects`` (n, 4) of a place in ``cell``: whether it leaves every other
    object a hand whose path to it the footprint does not cross (other objects in that
    path may be moved; this one would be put there).

    The objects are ``others`` (the perceived objects but the one carried) and, in every
    unknown cell deeper than ``cell``, one of :data:`NOMINAL_SIZE` at the cell's centre:
    what the search will uncover there must be taken too. The MRF's cells say only that
    an object hides (and blocks) the cells behind it in its own column; the hand's housing
    is wider than a column, so a place beside that line can block an object behind it in
    the next column, which the planners cannot foresee (measured: a front object shuttled
    between the two columns either side of one it was to clear, for 30 moves). Objects in
    the cell's own column behind it are left to the planners."""
    boxes = [(o.lo, o.hi) for o in others]
    boxes += [nominal_box(belief, i) for i in unknown_cells_behind(belief, cell)]
    keeps = np.ones(len(rects), dtype=bool)
    for lo, hi in boxes:
        row, col = belief.cells.cell_of(float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2)
        if col == cell[1] and row > cell[0]:
            continue
        paths = [pick_rects(hand, lo, hi) for hand in hands_for_row(belief, row)]
        keeps &= np.any([~rects_overlap(r, rects).any(axis=0) for r in paths], axis=0)
    return keeps


# An object not yet seen, for the grasp paths a place keeps free (m: x, y, height): the
# narrow end of the categories' objects, so that a place is not refused for a guess.
NOMINAL_SIZE = (0.06, 0.06, 0.12)


def unknown_cells_behind(belief: ContextualShelfBelief, cell: Cell) -> list[int]:
    """Indices of the unknown cells in other columns than ``cell``'s, deeper than it."""
    state = belief.state
    out = []
    for i, status in enumerate(state.status):
        r, c = state.cell(i)
        if status == CellStatus.UNKNOWN and c != cell[1] and r > cell[0]:
            out.append(i)
    return out


def nominal_box(belief: ContextualShelfBelief, index: int) -> tuple[np.ndarray, np.ndarray]:
    """``lo, hi`` of a :data:`NOMINAL_SIZE` box at the centre of cell ``index``."""
    x, y = belief.cells.center(*belief.state.cell(index))
    dx, dy, h = NOMINAL_SIZE
    z = belief.shelf.support_z
    return (np.array([x - dx / 2, y - dy / 2, z]), np.array([x + dx / 2, y + dy / 2, z + h]))


def _size(belief: ContextualShelfBelief, box: ObjectBox) -> np.ndarray:
    size = box.hi - box.lo
    size[2] = box.hi[2] - belief.shelf.support_z
    return size


def take_refusal(belief: ContextualShelfBelief, box: ObjectBox,
                 params: Any) -> list[list[int]] | None:
    """Whether no hand that reaches ``box`` can take it from where it stands, wherever it
    was to go (None: one can), and what is in the way: the cells of the perceived objects
    every such hand meets (the one move model's footprints), empty when the object is too
    wide for the gripper or a wall is in the way (nothing to move)."""
    if box.width > max_width(params):
        return []
    others = [o for o in belief.shelf.perceived if o.id != box.id]
    olo = np.array([o.lo for o in others]).reshape(-1, 3)
    ohi = np.array([o.hi for o in others]).reshape(-1, 3)
    row = belief.cells.cell_of(float(box.center[0]), float(box.center[1]))[0]
    hits: set[int] = set()
    for hand in hands_for_row(belief, row):
        hit, walls = collisions(pick_rects(hand, box.lo, box.hi), olo, ohi)
        if not hit and not walls:
            return None
        if walls:
            return []
        hits.update(hit)
    cells = {belief.cells.cell_of(float(others[i].center[0]), float(others[i].center[1]))
             for i in sorted(hits)}
    return [list(c) for c in sorted(cells)]


@dataclass(kw_only=True)
class CellPlan(Plan):
    """A cell action as the shelf search's move: its plan, the object's label and (a
    relocate) the two cells."""

    inner: Plan  # the shelf search primitive's plan
    label: str
    cells: list[list[int]] | None = None


class _CellPrimitive(ArmPrimitive):
    """Runs the shelf search's primitive ``inner`` on a cell action; the outcome also
    says which object (``label``) and, for a relocate, the cells."""

    primitive_name: ClassVar[str]  # its registered name, which its plans carry
    inner_type: type[Relocate | Remove | Replace | Push]
    inner: Any  # an inner_type, each with its own plan type

    def __init__(self) -> None:
        self.inner = self.inner_type()

    def inner_target(self, belief: ContextualShelfBelief,
                     target: Any) -> tuple[Any, str, list[list[int]] | None]:
        """What ``inner`` plans for the cell action ``target``, the object's label and
        (a relocate) the two cells."""
        raise NotImplementedError  # pragma: no cover - abstract

    takes_object: ClassVar[bool] = False  # grasps the object where it stands (relocate, remove)

    def plan(self, belief: Any, target: Any, params: Any) -> CellPlan:
        b = require_contextual_shelf(belief, self.primitive_name)
        try:
            inner_target, label, cells = self.inner_target(b, target)
            inner = self.inner.plan(b.shelf, inner_target, params)
        except PrimitiveFailure as failure:
            if failure.reason in (FailureReason.COLLISION, FailureReason.BLOCKED,
                                  FailureReason.UNREACHABLE) and self.takes_object:
                refusal = self._take_refusal(b, target, params)
                if refusal is not None:
                    raise PrimitiveFailure(failure.reason, failure.detail, about="object",
                                           blocked_by=refusal) from None
            raise
        return CellPlan(self.primitive_name, inner.target, inner=inner, label=label, cells=cells)

    def _take_refusal(self, b: ContextualShelfBelief, target: Any,
                      params: Any) -> list[list[int]] | None:
        """:func:`take_refusal` for the object the action takes (None: no such object)."""
        try:
            source = target[0] if self.primitive_name.endswith(("relocate", "push")) else target
            _, box = object_at(b, source)
        except (PrimitiveFailure, TypeError, IndexError):
            return None
        return take_refusal(b, box, params)

    def execute(self, robot: ArmRobot, plan: CellPlan) -> Execution:
        outcome = yield from self.inner.execute(robot, plan.inner)
        # The remove's outcome is the tray's record too: the robot knows what it holds.
        outcome["label"] = plan.label
        if plan.cells is not None:
            outcome["cells"] = plan.cells
        return outcome


C = TypeVar("C", bound=type[_CellPrimitive])


def _cell_primitive(name: str, alias: str | None, doc: str,
                    params: type = PickPlaceParams) -> Callable[[C], C]:
    """Register a cell primitive under ``name`` (``alias``: its deprecated old name); its
    plans carry the name."""

    def deco(cls: C) -> C:
        cls.primitive_name = name
        register_primitive(name, params=params, aliases=(alias,) if alias else (),
                           doc=doc)(cls)
        return cls

    return deco


def cell_move(b: ContextualShelfBelief, target: Any) -> tuple[Cell, Cell, str, ObjectBox]:
    """A ``[[r, c], [r2, c2]]`` action's two cells, and the label and perceived box of the
    visible object in the first."""
    try:
        src, dst = target
    except (TypeError, ValueError):
        raise PrimitiveFailure(FailureReason.NO_TARGET,
                               f"expected [[row, col], [row, col]], got {target!r}") from None
    label, box = object_at(b, src)
    return parse_cell(src), parse_cell(dst), label, box


def shifted_move(box: ObjectBox, x: float, y: float) -> Move:
    """A front pick of ``box`` with its footprint centre moved to ``(x, y)``."""
    shift = np.array([x - box.center[0], y - box.center[1], 0.0])
    return Move(box.id, "pick", tuple(box.lo), tuple(box.hi), tuple(box.lo + shift),
                tuple(box.hi + shift))


@_cell_primitive("shelf_contextual.relocate", "shelf.relocate",
                 "Move the shelf object of one MRF cell to a free place of another, "
                 "preferring places that leave every other object a hand to take it with.")
class ShelfRelocate(_CellPrimitive):
    targets = ("action", "move")
    inner_type = Relocate
    takes_object = True

    def inner_target(self, b: ContextualShelfBelief,
                     target: Any) -> tuple[Move, str, list[list[int]]]:
        src, dst, label, box = cell_move(b, target)
        spot = place_in_cell(b, dst, _size(b, box), moving=box)
        return shifted_move(box, float(spot[0]), float(spot[1])), label, [list(src), list(dst)]


@_cell_primitive("shelf_contextual.remove", "shelf.remove",
                 "Take the shelf object of one MRF cell to the holding tray.")
class ShelfRemove(_CellPrimitive):
    targets = ("action", "cell")
    inner_type = Remove
    takes_object = True

    def inner_target(self, b: ContextualShelfBelief, target: Any) -> tuple[int, str, None]:
        label, box = object_at(b, target)
        if b.state.held is not None:
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"the robot already holds {b.state.held!r} on its tray")
        return box.id, label, None


@_cell_primitive("shelf_contextual.replace", "shelf.replace",
                 "Put the held object back from the tray onto a free place of an MRF cell.")
class ShelfReplace(_CellPrimitive):
    targets = ("action", "cell")
    inner_type = Replace

    def inner_target(self, b: ContextualShelfBelief,
                     target: Any) -> tuple[dict[str, Any], str, None]:
        held = b.state.held
        record = b.held.get(held) if held is not None else None
        if record is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object is held on the tray")
        cell = parse_cell(target)
        spot = place_in_cell(b, cell, np.asarray(record["size"], dtype=float))
        return {**record, "destination": [float(spot[0]), float(spot[1])]}, str(held), None


@_cell_primitive("shelf_contextual.push", None,
                 "Push the shelf object of one MRF cell sideways towards another cell (the "
                 "relocate's fallback for an object too wide to grasp).", params=PushParams)
class ShelfPush(_CellPrimitive):
    targets = ("action", "move")
    inner_type = Push

    def inner_target(self, b: ContextualShelfBelief,
                     target: Any) -> tuple[Move, str, list[list[int]]]:
        src, dst, label, box = cell_move(b, target)
        if box.width <= max_width(PickPlaceParams()):
            # Pushing a narrow, tall object in a crowded shelf topples it (measured: 18 of
            # the 35 4x3 searches that pushed graspable objects knocked one over).
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"object {label} is {box.width * 1000:.0f} mm wide: the "
                                   "gripper holds it, so it is not pushed")
        # Towards the destination cell's centre: the push goes sideways only, as far as
        # known-free space allows (a failed pick's fallback push).
        x, y = b.cells.center(*dst)
        return shifted_move(box, x, y), label, [list(src), list(dst)]
