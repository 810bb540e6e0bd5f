"""Grid worlds as the robot sees them: cells, one front view, and accumulated knowledge.

A grid world (thesis 3.2) is seen from the front: row 0 is nearest the
camera, and in each column the camera sees the cells up to and including the
first object. The grid world produces a :class:`GridView` per observation;
grid perception folds views into a belief whose :class:`Knowledge` (bit
masks) the exploration planner searches over.

    >>> Knowledge.parse("? ?").unknown_count
    2
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

Cell = tuple[int, int]  # (row, col), row 0 = front
Move = tuple[Cell, Cell]  # (src, dst)


@dataclass(frozen=True)
class GridView:
    """One observation of a grid from the front: the visible cells and what they hold."""

    rows: int
    cols: int
    free: frozenset[Cell]
    objects: Mapping[Cell, str]  # visible object cells -> object label
    time: float = 0.0
    # The robot's own moves since the previous view (it knows where it picked and
    # placed, even when the emptied cell is hidden behind the placed object).
    moved: tuple[tuple[Cell, Cell], ...] = ()

    @property
    def cells(self) -> frozenset[Cell]:
        return self.free | frozenset(self.objects)


@dataclass(frozen=True)
class Knowledge:
    """What the robot knows of the grid, as bit masks (bit ``r * cols + c``).

    ``known`` holds free and occupied cells; ``occupied`` is a subset of it.
    """

    rows: int
    cols: int
    known: int
    occupied: int

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise ValueError(f"grid must be at least 1x1, got {self.rows}x{self.cols}")
        if self.occupied & ~self.known:
            raise ValueError("occupied cells must be known")

    @property
    def full(self) -> int:
        return (1 << (self.rows * self.cols)) - 1

    @property
    def unknown(self) -> int:
        return self.full & ~self.known

    @property
    def unknown_count(self) -> int:
        return self.unknown.bit_count()

    def bit(self, cell: Cell) -> int:
        return 1 << (cell[0] * self.cols + cell[1])

    def state(self, cell: Cell) -> str:
        b = self.bit(cell)
        if not self.known & b:
            return "unknown"
        return "occupied" if self.occupied & b else "free"

    @classmethod
    def parse(cls, text: str) -> Knowledge:
        """A grid drawn as text: top line = back row, bottom line = front row.

        ``.`` free, ``o`` (or ``#``, ``T``) occupied, ``?`` unknown; spaces ignored.
        """
        lines = [ln.replace(" ", "") for ln in text.strip().splitlines() if ln.strip()]
        if not lines or len({len(ln) for ln in lines}) != 1:
            raise ValueError("grid text needs rows of equal length")
        rows, cols = len(lines), len(lines[0])
        known = occupied = 0
        for i, line in enumerate(lines):
            r = rows - 1 - i
            for c, ch in enumerate(line):
                b = 1 << (r * cols + c)
                if ch == ".":
                    known |= b
                elif ch in "o#T":
                    known |= b
                    occupied |= b
                elif ch != "?":
                    raise ValueError(f"unknown grid character {ch!r}")
        return cls(rows, cols, known, occupied)

    def render(self) -> str:
        lines = []
        for r in reversed(range(self.rows)):
            line = []
            for c in range(self.cols):
                s = self.state((r, c))
                line.append({"unknown": "?", "free": ".", "occupied": "o"}[s])
            lines.append(" ".join(line))
        return "\n".join(lines)
