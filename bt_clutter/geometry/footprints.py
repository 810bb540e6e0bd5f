"""Brick footprints known a priori: the largest one, and whether a measured footprint can be one brick.

A perceived "brick" larger than every known brick is several same-coloured
bricks in contact that colour clustering could not separate: region states
call such a region cluttered, the grasp test never picks it whole.

    >>> is_oversize(0.066, 0.034), is_oversize(0.08, 0.03)
    (False, True)
"""

from __future__ import annotations

from bt_clutter.domain.duplo import BRICK_SIZES

MAX_LENGTH = max(s[0] for s in BRICK_SIZES.values())
MAX_WIDTH = max(s[1] for s in BRICK_SIZES.values())


def is_oversize(length: float, width: float, tolerance: float = 0.01) -> bool:
    """True when a footprint cannot be one known brick (several bricks merged)."""
    return length > MAX_LENGTH + tolerance or width > MAX_WIDTH + tolerance
