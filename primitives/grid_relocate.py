"""``grid.relocate``: move one visible object to a visible free cell of the grid.

The target is a move ``[[src_row, src_col], [dst_row, dst_col]]`` (row 0 =
front), as the exploration planner writes them. ``plan`` checks it against the
belief only — the source must be a known object with nothing in front of it,
the destination a known-free cell with nothing in front of it — so a plan
never relies on what the robot has not seen. ``execute`` asks the grid robot
to move the object, which takes ``duration`` simulated seconds, in one tick.

    >>> from bt_clutter.beliefs.grid import GridView
    >>> from bt_clutter.perception.grid import grid_perception
    >>> b = grid_perception(GridView(1, 2, frozenset({(0, 1)}), {(0, 0): "obj0"}), None)
    >>> plan = GridRelocate().plan(b, [[0, 0], [0, 1]], GridActionParams())
    >>> plan.src, plan.dst, plan.duration
    ((0, 0), (0, 1), 1.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from bt_clutter.perception.grid import CellState, GridBelief
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._search import GridActionParams
from bt_clutter.registry import register_primitive

Cell = tuple[int, int]


@dataclass(kw_only=True)
class RelocatePlan(Plan):
    """One move of a visible object to a visible free cell."""

    src: Cell
    dst: Cell
    duration: float


def _cell(value: Any) -> Cell:
    r, c = value
    if isinstance(r, bool) or isinstance(c, bool):
        raise TypeError("cells are integer pairs")
    return int(r), int(c)


def parse_move(target: Any) -> tuple[Cell, Cell]:
    """``[[r, c], [r, c]]`` or ``{"src": [r, c], "dst": [r, c]}`` -> (src, dst)."""
    try:
        if isinstance(target, dict):
            return _cell(target["src"]), _cell(target["dst"])
        src, dst = target
        return _cell(src), _cell(dst)
    except (TypeError, ValueError, KeyError):
        raise PrimitiveFailure(FailureReason.NO_TARGET,
                               f"expected a move [[row, col], [row, col]], got {target!r}") from None


def check_move(belief: GridBelief, src: Cell, dst: Cell) -> None:
    """Raise PrimitiveFailure unless ``src -> dst`` is valid on ``belief``."""
    rows, cols = belief.rows, belief.cols
    for cell in (src, dst):
        if not (0 <= cell[0] < rows and 0 <= cell[1] < cols):
            raise PrimitiveFailure(FailureReason.UNREACHABLE,
                                   f"cell {list(cell)} is outside the {rows}x{cols} grid")
    if src == dst:
        raise PrimitiveFailure(FailureReason.NO_TARGET, f"source and destination are both {list(src)}")
    if belief.state[src] != CellState.OCCUPIED:
        raise PrimitiveFailure(FailureReason.NO_TARGET, f"no known object at {list(src)}")
    if not belief.is_visible(src):
        raise PrimitiveFailure(FailureReason.UNREACHABLE, f"object at {list(src)} is occluded")
    if belief.state[dst] != CellState.FREE:
        raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {list(dst)} is not known free")
    if not belief.is_visible(dst):
        raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {list(dst)} is occluded")


@register_primitive("grid.relocate", params=GridActionParams,
                    doc="Move a visible grid object to a visible free cell.")
class GridRelocate:
    """Relocate primitive of the grid world (thesis 3.2: objects are moved, never removed)."""
    targets = ("action", "move")

    def plan(self, belief: Any, target: Any, params: GridActionParams) -> RelocatePlan:
        if not isinstance(belief, GridBelief):
            raise PrimitiveFailure(FailureReason.ERROR, "grid.relocate needs a grid belief "
                                   "(observe with pipeline: grid)")
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no move to execute")
        src, dst = parse_move(target)
        check_move(belief, src, dst)
        return RelocatePlan("grid.relocate", [list(src), list(dst)], src=src, dst=dst,
                            duration=params.duration)

    def execute(self, robot: Any, plan: RelocatePlan) -> Execution:
        if robot is None:
            raise PrimitiveFailure(FailureReason.ERROR, "no robot")
        robot.move(plan.src, plan.dst, plan.duration)
        yield
        return {"moved": [list(plan.src), list(plan.dst)]}
