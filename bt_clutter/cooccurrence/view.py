"""One observation of a contextual grid world, seen from the front.

Like the grid world's view (thesis 3.2: per column, the cells up to and
including the first object), plus what a contextual search needs to know
about itself and its task: which object the second gripper holds and which
object it is looking for (label and category c*). Object labels are opaque
("obj7", "target"): a category is learnt only by categorizing.

    >>> v = ContextualView(1, 2, frozenset({(0, 1)}), {(0, 0): "obj0"}, target_category="Bowls")
    >>> sorted(v.cells)
    [(0, 0), (0, 1)]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

Cell = tuple[int, int]


@dataclass(frozen=True)
class ContextualView:
    rows: int
    cols: int
    free: frozenset[Cell]  # visible free cells
    objects: Mapping[Cell, str]  # visible object cells -> label
    time: float = 0.0
    moved: tuple[tuple[Cell, Cell], ...] = ()  # the robot's relocations since the last view
    held: str | None = None  # label of the object in the second gripper
    target_label: str = "target"
    target_category: str = ""  # c*, a category name of the context

    @property
    def cells(self) -> frozenset[Cell]:
        return self.free | frozenset(self.objects)


@dataclass(frozen=True)
class ObjectImage:
    """What a categorizer is shown of one object (the grid world's stand-in for a photo).

    ``category`` is what the picture shows to a person who knows the categories
    (the simulator renders it from its ground truth, as a camera renders pixels);
    only categorizers look at it."""

    label: str
    name: str  # e.g. "red mug"
    category: str
