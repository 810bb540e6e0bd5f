"""Shared checks of the contextual-search primitives (remove, replace, categorize).

They plan on the search state of a contextual belief
(:func:`bt_clutter.beliefs.contextual.as_search_state`), so they work with any
world whose perception produces one, and take cells as ``[row, col]``. What
they ask of the robot is :class:`SearchRobot` (the contextual grid's robot
implements it; a shelf robot that wants these primitives would too).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from bt_clutter.beliefs.contextual import as_search_state
from bt_clutter.beliefs.search_state import CellStatus, SearchState
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure, referenced

Cell = tuple[int, int]


@dataclass(frozen=True)
class GridActionParams:
    """Parameters of the grid robots' actions (``grid.relocate``, ``contextual_grid.remove``,
    ``contextual_grid.replace``)."""

    duration: float = param(1.0, doc="simulated seconds the action takes", unit="s")


@dataclass(kw_only=True)
class HandPlan(Plan):
    """A remove from or a replace to one cell, with the second gripper's object."""

    cell: Cell
    label: str
    duration: float


class HandAction:
    """The second gripper's actions (remove, replace): one robot call on one cell, taking
    the action's duration in one tick; the outcome names the cell and the object."""

    outcome_key: str = ""  # "removed" / "replaced"

    def act(self, robot: SearchRobot, plan: HandPlan) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def execute(self, robot: SearchRobot | None, plan: HandPlan) -> Execution:
        if robot is None:
            raise PrimitiveFailure(FailureReason.ERROR, "no robot")
        self.act(robot, plan)
        yield
        return {self.outcome_key: list(plan.cell), "label": plan.label}


class SearchRobot(Protocol):
    """The robot of a contextual search: a second gripper and a categorizer's camera."""

    def move(self, src: Cell, dst: Cell, duration: float) -> None:
        """Relocate the visible object at ``src`` to the visible free cell ``dst``."""
        ...

    def remove(self, src: Cell, duration: float) -> None:
        """Take the visible object at ``src`` into the second gripper (one at most)."""
        ...

    def replace(self, dst: Cell, duration: float) -> None:
        """Put the held object on the visible free cell ``dst``."""
        ...

    def photograph(self, label: str) -> Any:
        """The picture of a visible object a categorizer is shown (an ``ObjectImage``)."""
        ...

    def wait_for_service(self, seconds: float, cost: float = 0.0) -> None:
        """Wait ``seconds`` of simulated time for an external service charging ``cost``."""
        ...


def search_state(belief: Any, primitive: str) -> SearchState:
    state = as_search_state(belief)
    if state is None:
        raise PrimitiveFailure(FailureReason.ERROR, f"{primitive} needs a contextual belief "
                               "(observe with pipeline: contextual)")
    return state


def parse_cell(target: Any) -> Cell:
    """``[row, col]`` or ``{cell: [row, col]}`` -> (row, col); PrimitiveFailure(no_target)
    otherwise."""
    target = referenced(target, "cell")
    try:
        r, c = target
        if isinstance(r, bool) or isinstance(c, bool):
            raise TypeError
        return int(r), int(c)
    except (TypeError, ValueError):
        raise PrimitiveFailure(FailureReason.NO_TARGET,
                               f"expected a cell [row, col], got {target!r}") from None


def cell_index(state: SearchState, cell: Cell) -> int:
    if not (0 <= cell[0] < state.rows and 0 <= cell[1] < state.cols):
        raise PrimitiveFailure(FailureReason.UNREACHABLE,
                               f"cell {list(cell)} is outside the {state.rows}x{state.cols} grid")
    return state.index(cell)


def check_visible_object(state: SearchState, cell: Cell) -> str:
    """The label of the visible object at ``cell``; PrimitiveFailure otherwise."""
    i = cell_index(state, cell)
    if state.status[i] != CellStatus.OCCUPIED or i not in state.occupants:
        raise PrimitiveFailure(FailureReason.NO_TARGET, f"no known object at {list(cell)}")
    if not state.is_visible(i):
        raise PrimitiveFailure(FailureReason.UNREACHABLE, f"object at {list(cell)} is occluded")
    return state.occupants[i]


def check_visible_free(state: SearchState, cell: Cell) -> None:
    i = cell_index(state, cell)
    if state.status[i] != CellStatus.FREE:
        raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {list(cell)} is not known free")
    if not state.is_visible(i):
        raise PrimitiveFailure(FailureReason.BLOCKED, f"destination {list(cell)} is occluded")
