"""Where a described brick that perception does not show pickable may be hiding.

Finding one brick (``trees/find_brick.yaml``: "the red 2x4") in a pile needs to know
which perceived region to perturb when the brick is not seen pickable. A top-down
camera sees every brick lying in one layer on the table, so a brick it does not see
can only be *under* something; and a brick it sees only in part shows its colour but
the wrong footprint (a 2x4 half under another reads as a 2x2) or is covered. Each
region is scored by three counts, all from the belief only::

    score = match_weight  * (bricks seen matching the description, not pickable)
          + colour_weight * (bricks of the colour seen with another size class)
          + hidden_weight * (hidden volume / the described brick's volume)

* a match that is not pickable is the brick itself, covered or hemmed in;
* a brick of the colour with the other size is most often the brick partly seen
  (perception reads a partly hidden 2x4 as a 2x2), else a distractor;
* the *hidden volume* is the space under the region's visible surface deeper than one
  brick layer: on a 5 mm grid over the region's points, the height of the highest
  point of each cell above the table less one brick height (a one-layer region hides
  nothing). Divided by the described brick's volume, it is how many such bricks could
  lie unseen there.

A region scoring 0 (one layer, nothing of the colour) cannot hide the brick::

    scores = hiding_scores(belief, "red", "2x4", pickable_ids=[3, 5])
    scores[0].region, scores[0].score     # the region most likely to hide it
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from bt_clutter.beliefs.table import Region, TableBelief
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES

# Side of the grid cells the hidden volume is summed over (m).
CELL = 0.005
MATCH_WEIGHT = 3.0
COLOUR_WEIGHT = 1.0
HIDDEN_WEIGHT = 1.0


@dataclass(frozen=True)
class HidingScore:
    """How likely one region hides the described brick, and why."""

    region: int
    score: float
    matches: int  # bricks seen matching the description, not pickable
    colour: int  # bricks of the colour seen with the other size class
    hidden_bricks: float  # described bricks that fit in the hidden volume

    def describe(self) -> str:
        return (f"region {self.region}: score {self.score:.2f} ({self.matches} covered "
                f"match(es), {self.colour} of the colour, room for {self.hidden_bricks:.1f} "
                "hidden)")


def hidden_volume(points: np.ndarray, table_z: float, cell: float = CELL,
                  layer: float = BRICK_HEIGHT) -> float:
    """Volume (m³) under the visible surface of ``points`` (N, 3) deeper than ``layer``:
    per ``cell``-sized grid cell, the highest point's height above ``table_z`` less
    ``layer`` (not below 0), times the cell's area."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) == 0:
        return 0.0
    ij = np.floor(pts[:, :2] / cell).astype(np.int64)
    _, inverse = np.unique(ij, axis=0, return_inverse=True)
    tops = np.full(int(inverse.max()) + 1, -np.inf)
    np.maximum.at(tops, inverse.ravel(), pts[:, 2] - table_z)
    return float(np.sum(np.clip(tops - layer, 0.0, None)) * cell * cell)


def region_score(belief: TableBelief, region: Region, color: str, size: str,
                 pickable_ids: Iterable[int] = (), *, match_weight: float = MATCH_WEIGHT,
                 colour_weight: float = COLOUR_WEIGHT,
                 hidden_weight: float = HIDDEN_WEIGHT) -> HidingScore:
    """The :class:`HidingScore` of one region (see the module docstring)."""
    pickable = set(pickable_ids)
    bricks = belief.bricks_in(region)
    matches = sum(1 for b in bricks if b.color == color and b.size == size
                  and b.id not in pickable)
    colour = sum(1 for b in bricks if b.color == color and b.size != size)
    length, width, height = BRICK_SIZES[size]
    hidden = hidden_volume(region.points, float(belief.table_z)) / (length * width * height)
    score = match_weight * matches + colour_weight * colour + hidden_weight * hidden
    return HidingScore(region.id, float(score), matches, colour, float(hidden))


def hiding_scores(belief: TableBelief, color: str, size: str,
                  pickable_ids: Iterable[int] = (), **weights: float) -> list[HidingScore]:
    """Every region's :class:`HidingScore`, most likely first (ties: larger region, then
    lower id); regions scoring 0 are left out."""
    ids = list(pickable_ids)
    scored = [region_score(belief, r, color, size, ids, **weights) for r in belief.regions]
    sizes = {r.id: len(r.brick_ids) for r in belief.regions}
    scored = [s for s in scored if s.score > 0]
    return sorted(scored, key=lambda s: (-s.score, -sizes[s.region], s.region))
