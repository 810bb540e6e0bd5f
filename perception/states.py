"""The state of a region (thesis 2.3, Fig. 2.3) from its bricks and its cloud height.

* piled: the region's cloud rises clearly above one brick layer
  (``pile_height``, default 1.5 x 19.2 mm): something lies on something;
* cluttered: some brick is close to or touches another (``neighbours > 0``),
  or a "brick" is larger than any known brick, i.e. same-coloured bricks in
  contact that colour clustering could not separate;
* uncluttered: otherwise — every brick can be segmented and grasped alone.

    >>> region_state(max_height=0.019, neighbours=[0, 0], footprints=[(0.032, 0.032)])
    <RegionState.UNCLUTTERED: 'uncluttered'>

"Piled" needs something on top of something: a region holding one brick of a
known footprint is never piled unless it is taller than a brick lying on its
side (31.8 mm), so a brick a tumble knocked over is picked, not tumbled again.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from bt_clutter.beliefs.table import RegionState
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES
from bt_clutter.geometry.footprints import is_oversize

PILE_HEIGHT = 1.5 * BRICK_HEIGHT
# Tallest a single brick stands when lying on its side, with a rendering margin.
SINGLE_BRICK_HEIGHT = max(s[1] for s in BRICK_SIZES.values()) + 0.004


def region_state(
    max_height: float,
    neighbours: Iterable[int],
    footprints: Iterable[Sequence[float]] = (),
    *,
    pile_height: float = PILE_HEIGHT,
    size_tolerance: float = 0.01,
) -> RegionState:
    """State of one region from its height above the table, neighbour counts and footprints."""
    neighbours, footprints = list(neighbours), list(footprints)
    single = len(footprints) == 1 and not is_oversize(float(footprints[0][0]),
                                                      float(footprints[0][1]), size_tolerance)
    if max_height > (max(pile_height, SINGLE_BRICK_HEIGHT) if single else pile_height):
        return RegionState.PILED
    if any(n > 0 for n in neighbours):
        return RegionState.CLUTTERED
    if any(is_oversize(float(f[0]), float(f[1]), size_tolerance) for f in footprints):
        return RegionState.CLUTTERED
    return RegionState.UNCLUTTERED
