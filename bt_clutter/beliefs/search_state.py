"""What the robot knows during a contextual search: the belief interface of chapter 4.

A :class:`SearchState` is the thesis' state space S (4.4): every cell is
*unknown* (never seen), *free*, or *occupied* by a known object whose category
is known (categorized) or not; it also knows which object the second gripper
holds (at most one, ``remove``/``replace``), and the search task: the target's
label and category ``c*``. Planners, task nodes and perception for any world
(the grid here, a shelf seen through a depth camera later) share this type; it
holds no simulator state.

Two layers, because the MRF (eq. 4.1) is over the world *before any action*:

* ``status`` — the cells now (free / occupied / unknown), for visibility and
  moves. The grid is seen from the front (row 0): a cell is visible when every
  cell in front of it in its column is free.
* ``original`` — what each cell held when first seen (-1 never seen, 0 free,
  1 an object), and each object's ``origin`` cell. A cell is first seen before
  anything can be put into it (objects go only to visible cells), so the first
  sighting is the original content. This is the evidence of eq. 4.6
  (:meth:`SearchState.evidence`): free cells, categorized objects' origins (K),
  uncategorized objects' origins (O).

Cells are indices ``row * cols + col``; :meth:`SearchState.index` and
:meth:`SearchState.cell` convert. States are immutable; moves return new
states (the planners simulate with them).

    >>> s = SearchState.empty(2, 2, target_category=1)
    >>> s = s.observed(free=[(0, 1), (1, 1)], objects={(0, 0): "obj0"})
    >>> s.visible_objects(), s.visible_free(), s.unseen_cells()
    ([0], [1, 3], [2])
    >>> s.reveal_order(0)
    [2]
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import IntEnum
from functools import cached_property

import numpy as np

from bt_clutter.cooccurrence.evidence import Evidence

Cell = tuple[int, int]
TARGET_LABEL = "target"
# A move as the robot tried it: (kind, the object's label, from cell, to cell), -1 for
# the second gripper (remove: to -1; replace: from -1). Kind TAKE refuses every relocate
# and remove of the object from that cell: the robot could not take it from there at all
# (its grasp is blocked, or it is too wide), wherever it was to go; its last field is a
# cell whose object was in the way (-1: none named), one key per such cell.
MoveKey = tuple[str, str, int, int]
TAKE = "take"


class CellStatus(IntEnum):
    UNKNOWN = 0
    FREE = 1
    OCCUPIED = 2


# The planners' look-ahead compares cells' statuses millions of times; an enum member's
# lookup costs a metaclass call each time, so hot paths compare with these plain ints.
UNKNOWN, FREE, OCCUPIED = int(CellStatus.UNKNOWN), int(CellStatus.FREE), int(CellStatus.OCCUPIED)


@dataclass(frozen=True)
class SearchObject:
    """An object the robot has seen: where it was first seen, is now, and its category."""

    label: str
    origin: int  # cell index of its first sighting (its MRF variable)
    cell: int | None  # current cell index; None while held in the second gripper
    category: int | None = None  # cell-variable state 1..N_c once categorized


@dataclass(frozen=True, eq=False)
class SearchState:
    rows: int
    cols: int
    status: np.ndarray  # (m,) CellStatus now
    original: np.ndarray  # (m,) -1 never seen, 0 free, 1 object, at first sighting
    objects: Mapping[str, SearchObject] = field(default_factory=dict)
    held: str | None = None
    target_label: str = TARGET_LABEL
    target_category: int = 1  # c*, a cell-variable state 1..N_c
    # Cells the robot can put an object into (None: all). The grid's robot reaches every
    # cell; the shelf's Panda only the front row (issue 13), so its moves go there.
    placeable: frozenset[int] | None = None
    # Moves the robot refused or failed (:meth:`move_key`): the planners do not propose
    # them again while the same object stands in the same place (issue 24).
    refused: frozenset[MoveKey] = frozenset()

    @classmethod
    def empty(cls, rows: int, cols: int, target_category: int = 1,
              target_label: str = TARGET_LABEL) -> SearchState:
        m = rows * cols
        return cls(rows, cols, np.zeros(m, dtype=np.int8), np.full(m, -1, dtype=np.int8),
                   {}, None, target_label, target_category)

    # -- geometry -------------------------------------------------------------
    @property
    def n_cells(self) -> int:
        return self.rows * self.cols

    def index(self, cell: Cell) -> int:
        r, c = cell
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            raise ValueError(f"cell {list(cell)} is outside the {self.rows}x{self.cols} grid")
        return r * self.cols + c

    def cell(self, index: int) -> Cell:
        r, c = divmod(int(index), self.cols)
        return (r, c)

    def column(self, col: int) -> list[int]:
        """Cell indices of a column, front to back."""
        return [r * self.cols + col for r in range(self.rows)]

    # -- what is where ----------------------------------------------------------
    @cached_property
    def occupants(self) -> dict[int, str]:
        """Current cell index -> label of the object in it."""
        return {o.cell: o.label for o in self.objects.values() if o.cell is not None}

    def object_at(self, index: int) -> SearchObject | None:
        label = self.occupants.get(index)
        return None if label is None else self.objects[label]

    def is_visible(self, index: int) -> bool:
        """Every cell in front of ``index`` in its column is free now."""
        r, c = divmod(index, self.cols)
        return all(self.status[k * self.cols + c] == FREE for k in range(r))

    def visible_objects(self) -> list[int]:
        """Cells of the objects nothing stands in front of (movable, categorizable)."""
        out = []
        for c in range(self.cols):
            for i in self.column(c):
                if self.status[i] == OCCUPIED:
                    out.append(i)
                if self.status[i] != FREE:
                    break
        return out

    def move_key(self, kind: str, cells: tuple[int, ...]) -> MoveKey | None:
        """What identifies a move for the refusal memory: its kind, the object it moves
        and the places it moves between; None for no move or no object there."""
        if kind == "relocate":
            src, dst = cells
        elif kind == "remove":
            src, dst = cells[0], -1
        elif kind == "replace":
            if self.held is None:
                return None
            return (kind, self.held, -1, int(cells[0]))
        else:
            return None
        label = self.occupants.get(int(src))
        return None if label is None else (kind, label, int(src), int(dst))

    def allows(self, kind: str, cells: tuple[int, ...]) -> bool:
        """False for a move the robot has refused or failed before (:attr:`refused`), or
        a relocate or remove of an object the robot could not take from its cell."""
        if not self.refused:
            return True
        key = self.move_key(kind, cells)
        if key in self.refused:
            return False
        return key is None or kind == "replace" or not any(
            k[0] == TAKE and k[1] == key[1] and k[2] == key[2] for k in self.refused)

    def visible_free(self) -> list[int]:
        """Free cells nothing stands in front of (destinations of relocate/replace)."""
        out = []
        for c in range(self.cols):
            for i in self.column(c):
                if self.status[i] != FREE:
                    break
                out.append(i)
        return out

    def destinations(self) -> list[int]:
        """Visible free cells the robot can put an object into (relocate, replace)."""
        free = self.visible_free()
        return free if self.placeable is None else [i for i in free if i in self.placeable]

    def unseen(self) -> np.ndarray:
        """(m,) mask of the cells never seen: the set U that can hold the target."""
        return self.original < 0

    def unseen_cells(self) -> list[int]:
        return [int(i) for i in np.flatnonzero(self.original < 0)]

    @property
    def unknown_count(self) -> int:
        return int(np.count_nonzero(self.status == UNKNOWN))

    def reveal_order(self, index: int) -> list[int]:
        """Unknown cells the camera would see, in order, if the object at ``index`` left.

        Looking back along its column: known-free cells are seen through, a known
        occupied cell stops the view, and each unknown cell is revealed — free
        (the view goes on) or occupied (it stops). The thesis' next states of a
        move (4.4.2) are the prefixes of this list."""
        r, c = divmod(index, self.cols)
        out = []
        for k in range(r + 1, self.rows):
            i = k * self.cols + c
            s = self.status[i]
            if s == OCCUPIED:
                break
            if s == UNKNOWN:
                out.append(i)
        return out

    @property
    def target_cell(self) -> int | None:
        o = self.objects.get(self.target_label)
        return None if o is None else o.cell

    @property
    def target_visible(self) -> bool:
        """The search is over: the target has been seen."""
        return self.target_label in self.objects

    def uncategorized_visible(self) -> list[int]:
        """Visible objects whose category is unknown (candidates of ``categorize``)."""
        return [i for i in self.visible_objects()
                if self.objects[self.occupants[i]].category is None]

    def evidence(self) -> Evidence:
        """Eq. 4.6's conditioning set over the original cell contents."""
        known: dict[int, int] = {int(i): 0 for i in np.flatnonzero(self.original == 0)}
        occupied: set[int] = set()
        for o in self.objects.values():
            if o.category is not None:
                known[o.origin] = o.category
            else:
                occupied.add(o.origin)
        return Evidence(known, frozenset(occupied))

    # -- updates (observations, categories, simulated moves) -----------------------
    def observed(self, free: Iterable[Cell], objects: Mapping[Cell, str],
                 moved: Iterable[tuple[Cell, Cell]] = (), held: str | None = None,
                 *, track_held: bool = True) -> SearchState:
        """The state after one observation: visible free cells and labelled objects.

        ``moved`` are the robot's own relocations since the last view (it knows
        where it placed an object even when the emptied cell is now hidden);
        ``held`` is what the second gripper holds now."""
        status = self.status.copy()
        original = self.original.copy()
        objs = dict(self.objects)
        for src, dst in moved:
            si, di = self.index(src), self.index(dst)
            label = self.occupants.get(si)
            if label is not None and status[si] == OCCUPIED:
                status[si] = FREE
                objs[label] = replace(objs[label], cell=di)
            status[di] = OCCUPIED
        for cell in free:
            i = self.index(cell)
            status[i] = FREE
            if original[i] < 0:
                original[i] = 0
        seen_now: dict[str, int] = {}
        for cell, label in objects.items():
            i = self.index(cell)
            seen_now[label] = i
            status[i] = OCCUPIED
            if original[i] < 0:
                original[i] = 1
        for label, i in seen_now.items():
            prev = objs.get(label)
            if prev is None:
                objs[label] = SearchObject(label, i, i)
            elif prev.cell != i:
                objs[label] = replace(prev, cell=i)
        # an object whose cell is now seen free or taken by another object has left it
        for label, o in list(objs.items()):
            if label in seen_now or o.cell is None:
                continue
            if status[o.cell] == FREE or any(
                    seen_now[x] == o.cell for x in seen_now):
                objs[label] = replace(o, cell=None)
        if track_held and held is not None and held in objs:
            objs[held] = replace(objs[held], cell=None)
        return replace(self, status=status, original=original, objects=objs,
                       held=held if track_held else self.held)

    def with_category(self, label: str, category: int) -> SearchState:
        if label not in self.objects:
            raise KeyError(f"no object {label!r} has been seen")
        objs = dict(self.objects)
        objs[label] = replace(objs[label], category=int(category))
        return replace(self, objects=objs)

    def relocated(self, src: int, dst: int) -> SearchState:
        """Simulated relocation (nothing revealed): the object at ``src`` moves to ``dst``."""
        label = self.occupants.get(src)
        if label is None:
            raise ValueError(f"no object at cell {list(self.cell(src))}")
        status = self.status.copy()
        status[src], status[dst] = FREE, OCCUPIED
        objs = dict(self.objects)
        objs[label] = replace(objs[label], cell=dst)
        return replace(self, status=status, objects=objs)

    def removed(self, src: int) -> SearchState:
        """Simulated removal into the second gripper (nothing revealed)."""
        label = self.occupants.get(src)
        if label is None:
            raise ValueError(f"no object at cell {list(self.cell(src))}")
        if self.held is not None:
            raise ValueError(f"already holding {self.held!r}")
        status = self.status.copy()
        status[src] = FREE
        objs = dict(self.objects)
        objs[label] = replace(objs[label], cell=None)
        return replace(self, status=status, objects=objs, held=label)

    def replaced(self, dst: int) -> SearchState:
        """Simulated replacement of the held object onto ``dst``."""
        if self.held is None:
            raise ValueError("nothing is held")
        status = self.status.copy()
        status[dst] = OCCUPIED
        objs = dict(self.objects)
        objs[self.held] = replace(objs[self.held], cell=dst)
        return replace(self, status=status, objects=objs, held=None)

    def render(self) -> str:
        """Text picture, back row first: ``?`` unknown, ``.`` free, ``o`` object,
        ``1..9`` categorized object (its state), ``T`` target."""
        lines = []
        for r in reversed(range(self.rows)):
            chars = []
            for c in range(self.cols):
                i = r * self.cols + c
                s = self.status[i]
                if s == UNKNOWN:
                    chars.append("?")
                elif s == FREE:
                    chars.append(".")
                else:
                    o = self.object_at(i)
                    if o is not None and o.label == self.target_label:
                        chars.append("T")
                    elif o is not None and o.category is not None:
                        chars.append(str(o.category) if o.category < 10 else "#")
                    else:
                        chars.append("o")
            lines.append(" ".join(chars))
        return "\n".join(lines)
