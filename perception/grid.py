"""Grid perception: what the robot sees of a grid world, accumulated into knowledge.

In the grid world (thesis section 3.2) "perception" is the visibility rule:
from the front, the robot sees in each column the cells up to and including
the first object. A :class:`GridView` is one such view; :func:`grid_perception`
folds views into a :class:`GridBelief` — every cell free, occupied or unknown.
Seen cells keep their state until seen again: nothing moves in the grid but
what the robot moves, and the view reports the robot's own moves (``moved``)
because moving an object forward in its own column hides the cell it left.
So the belief is exact about every cell ever seen and holds nothing that was
never seen.

    >>> view = GridView(2, 2, free=frozenset({(0, 1), (1, 1)}), objects={(0, 0): "obj0"})
    >>> b = grid_perception(view, None)
    >>> b.unknown_count, b.visible_objects()
    (1, [(0, 0)])
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from bt_clutter.beliefs.grid import Cell, GridView, Knowledge
from bt_clutter.params import Param
from bt_clutter.registry import register_perception


class CellState(IntEnum):
    UNKNOWN = 0
    FREE = 1
    OCCUPIED = 2


@dataclass
class GridBelief:
    """Free / occupied / unknown per cell (``state[row, col]``, row 0 = front)."""

    rows: int
    cols: int
    state: np.ndarray  # (rows, cols) int8 of CellState
    labels: dict[Cell, str] = field(default_factory=dict)  # known object cells -> label
    observations: int = 0

    @classmethod
    def empty(cls, rows: int, cols: int) -> GridBelief:
        return cls(rows, cols, np.zeros((rows, cols), dtype=np.int8))

    def copy(self) -> GridBelief:
        return GridBelief(
            self.rows, self.cols, self.state.copy(), dict(self.labels), self.observations
        )

    @property
    def unknown_count(self) -> int:
        return int(np.count_nonzero(self.state == CellState.UNKNOWN))

    @property
    def explored(self) -> bool:
        return self.unknown_count == 0

    def knowledge(self) -> Knowledge:
        """The planner's view of this belief (bit masks)."""
        known = occupied = 0
        for r in range(self.rows):
            for c in range(self.cols):
                s = self.state[r, c]
                b = 1 << (r * self.cols + c)
                if s != CellState.UNKNOWN:
                    known |= b
                if s == CellState.OCCUPIED:
                    occupied |= b
        return Knowledge(self.rows, self.cols, known, occupied)

    def is_visible(self, cell: Cell) -> bool:
        """True when every cell in front of ``cell`` in its column is known free."""
        r, c = cell
        return bool(np.all(self.state[:r, c] == CellState.FREE))

    def visible_objects(self) -> list[Cell]:
        """Known objects that nothing stands in front of (the movable ones)."""
        out = []
        for c in range(self.cols):
            for r in range(self.rows):
                s = self.state[r, c]
                if s == CellState.OCCUPIED:
                    out.append((r, c))
                if s != CellState.FREE:
                    break
        return out

    def find(self, label: str) -> Cell | None:
        """The known cell of the object labelled ``label``, if it has been seen."""
        for cell, name in self.labels.items():
            if name == label:
                return cell
        return None

    def log_to(self, recorder: object) -> None:
        """Known/unknown cells under ``world/belief`` (image, back row at the top)."""
        if not getattr(recorder, "enabled", False):
            return
        colors = np.array([(40, 40, 40), (235, 235, 235), (70, 110, 200)], dtype=np.uint8)
        img = colors[self.state[::-1]]
        img = np.kron(img, np.ones((24, 24, 1), dtype=np.uint8))
        recorder.image("world/belief", img)  # type: ignore[attr-defined]
        recorder.scalar("metrics/belief_unknown_cells", self.unknown_count)  # type: ignore[attr-defined]

    def render(self) -> str:
        """Text picture, back row first: ``?`` unknown, ``.`` free, ``o`` object, ``T`` target."""
        lines = []
        for r in reversed(range(self.rows)):
            chars = []
            for c in range(self.cols):
                s = self.state[r, c]
                if s == CellState.UNKNOWN:
                    chars.append("?")
                elif s == CellState.FREE:
                    chars.append(".")
                else:
                    chars.append("T" if self.labels.get((r, c)) == "target" else "o")
            lines.append(" ".join(chars))
        return "\n".join(lines)


def update_belief(previous: GridBelief | None, view: GridView, look: bool = True) -> GridBelief:
    """Overwrite the seen cells of ``previous`` (or an empty belief) with ``view``; with
    ``look=False`` only the robot's own moves (it knows where it put what) enter."""
    if previous is None or (previous.rows, previous.cols) != (view.rows, view.cols):
        belief = GridBelief.empty(view.rows, view.cols)
    else:
        belief = previous.copy()
    for src, dst in view.moved:
        label = belief.labels.pop(src, "")
        belief.state[src] = CellState.FREE
        belief.state[dst] = CellState.OCCUPIED
        belief.labels[dst] = label
    if not look:
        return belief
    for cell in view.free:
        belief.state[cell] = CellState.FREE
        belief.labels.pop(cell, None)
    for cell, label in view.objects.items():
        belief.state[cell] = CellState.OCCUPIED
        belief.labels[cell] = label
    belief.observations += 1
    return belief


@register_perception(
    "grid",
    worlds=("grid",),
    params={
        "reset": Param(bool, False, doc="forget previous knowledge (see only the current view)"),
        "look": Param(bool, True, doc="false: take only the robot's own moves, not the view "
                                      "(a plan observed once at its end, thesis Algorithm 1)"),
    },
)
def grid_perception(
    observation: GridView, previous: GridBelief | None = None, reset: bool = False,
    look: bool = True, **_: object
) -> GridBelief:
    """Grid view -> free/occupied/unknown belief, accumulated over observations."""
    if not isinstance(observation, GridView):
        raise TypeError(f"grid perception needs a GridView, got {type(observation).__name__}")
    return update_belief(None if reset else previous, observation, look)
