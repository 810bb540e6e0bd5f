"""Ground truth of finding one described brick (``trees/find_brick.yaml``): metrics only.

The tabletop world computes these when its ``find_color`` and ``find_size`` parameters
name the brick the tree looks for; nothing here reaches a tree or a planner::

    find_metrics(start, now, where, "red", "2x4", sort_by="color")
    # {"found_and_binned": 1, "other_bricks_moved": 2, "other_bricks_binned": 0, ...}

* ``found_and_binned`` — a brick of that colour and size lies in its bin (its label's:
  its colour when sorting by colour, its size when by size);
* ``other_bricks_moved`` — the other bricks (all but the binned described one, or all
  but the first described one when none is binned) displaced by more than
  :data:`MOVED_DISTANCE` from where they settled, binned or lost;
* ``other_bricks_binned`` — of those, the ones in a bin (a task that leaves the other
  bricks in place bins none).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from bt_clutter.domain.duplo import BrickSpec

# A brick moved when its centre is this far from where it settled (m).
MOVED_DISTANCE = 0.01


def described_indices(bricks: Sequence[BrickSpec], color: str, size: str) -> list[int]:
    """Indices of the bricks that fit the description (ground truth)."""
    return [i for i, b in enumerate(bricks) if b.color == color and b.size == size]


def find_metrics(start: Sequence[BrickSpec], now: Sequence[BrickSpec], where: Sequence[str],
                 color: str, size: str, sort_by: str = "color",
                 moved: float = MOVED_DISTANCE) -> dict[str, Any]:
    """The metrics of the module docstring from the settled poses ``start``, the poses
    ``now`` and each brick's place ``where`` (``table``, ``bin:<label>``, ``lost``,
    ``transit``), all in scene order."""
    described = described_indices(start, color, size)
    binned = [i for i in described
              if where[i] == f"bin:{color if sort_by == 'color' else size}"]
    found = binned[0] if binned else (described[0] if described else None)
    others = [i for i in range(len(start)) if i != found]

    def displaced(i: int) -> bool:
        if where[i].startswith("bin:") or where[i] == "lost":
            return True
        a, b = start[i], now[i]
        return math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) > moved

    return {
        "described_bricks": len(described),
        "found_and_binned": int(bool(binned)),
        "other_bricks_moved": sum(1 for i in others if displaced(i)),
        "other_bricks_binned": sum(1 for i in others if where[i].startswith("bin:")),
    }
