"""What the objects of each category look like on the shelf: shape, size and colour family.

Contextual object search on the shelf (thesis chapter 4 on the physical
shelf of 3.4) needs objects whose category a robot can tell from what its
camera sees: each category of the shipped context has a shape (box or
cylinder), a nominal size and a family of two colours. Objects of a category
vary about the nominal size (:data:`SIZE_JITTER`) and take either colour, and
colours are shared between categories, so no single feature gives the
category away: the categorizer (``shelf.categorize``) classifies the
perceived cluster by colour, size and shape together. Every size is graspable
from the front (at most 60 mm across, a turned box at most about 64 mm: the
hand closes around 68 mm at most) and at least 12 cm tall, so that each hides the 10 cm target standing behind it.

Known a priori, as the target's size and colour are: the scene generator
paints objects after it, the categorizer compares what it sees against it.

    >>> LOOKS["Bowls"].shape, LOOKS["Bowls"].colors
    ('cylinder', ('white', 'grey'))
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CategoryLook:
    shape: str  # "box" | "cylinder"
    size: tuple[float, float, float]  # box: x (depth), y (width), height; cylinder: d, d, height
    colors: tuple[str, str]  # keys of bt_clutter.domain.shelf.SHELF_COLORS
    mass: float = 0.15  # kg


# The shipped context's five categories (trees/contexts/default.yaml), two correlated groups:
# tableware (mugs & glasses, bowls, plates) and breakfast (food, drinks).
LOOKS: dict[str, CategoryLook] = {
    "Mugs & Glasses": CategoryLook("cylinder", (0.058, 0.058, 0.125), ("blue", "cyan"), 0.15),
    "Bowls": CategoryLook("cylinder", (0.06, 0.06, 0.145), ("white", "grey"), 0.15),
    "Plates": CategoryLook("box", (0.04, 0.054, 0.15), ("white", "yellow"), 0.15),
    "Breakfast Food": CategoryLook("box", (0.05, 0.052, 0.19), ("yellow", "green"), 0.18),
    "Breakfast Drinks": CategoryLook("cylinder", (0.056, 0.056, 0.2), ("green", "purple"), 0.18),
}
# Each object's size differs from its category's by up to this much per dimension (m).
SIZE_JITTER = 0.004


def look_of(category: str) -> CategoryLook:
    """The look of ``category``; KeyError naming the categories that have one."""
    try:
        return LOOKS[category]
    except KeyError:
        raise KeyError(f"no shelf look for category {category!r}; categories with one: "
                       f"{', '.join(LOOKS)}") from None
