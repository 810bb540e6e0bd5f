"""Seeded scenes for finding one described brick (``bt-clutter experiment find-brick``).

A scene is a cluttered, partly piled scene of :func:`~bt_clutter.sim.scenes.generate_scene`
holding exactly one brick of the description ("the red 2x4"): one brick of that size is
painted that colour, every other brick that would match gets another colour. When
``buried`` is asked, the chosen brick has at least one brick resting on it (ground truth:
a brick one level up whose footprint overlaps it, so the head camera cannot see all of
its top face); otherwise nothing rests on it. Pure and seeded, no simulator::

    bricks, k = find_scene(n_bricks=12, density=857.1, piled=4, buried=True, seed=3)
    bricks[k].color, bricks[k].size      # ('red', '2x4')
    covering(bricks, k)                  # >= 1: it is buried
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from bt_clutter.domain.duplo import BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.sim.scene_geometry import level, support_fraction
from bt_clutter.sim.scenes import generate_scene

# Scenes tried before giving up on a request (another seed of the generator each time).
ATTEMPTS = 200


def covering(bricks: Sequence[BrickSpec], index: int) -> int:
    """How many bricks rest on brick ``index``: one level up, over its footprint."""
    below = bricks[index]
    up = level(below) + 1
    return sum(1 for j, b in enumerate(bricks)
               if j != index and level(b) == up and support_fraction(b, [below]) > 0)


def find_scene(n_bricks: int = 12, density: float = 857.1, piled: int = 4,
               color: str = "red", size: str = "2x4", buried: bool = True,
               seed: int = 0) -> tuple[list[BrickSpec], int]:
    """A scene with exactly one ``color`` ``size`` brick, buried or not; returns the
    bricks and the index of the described one. Raises ``ValueError`` when no scene of
    the generator's fits after :data:`ATTEMPTS` seeds, or for unknown names."""
    if color not in COLORS or size not in BRICK_SIZES:
        raise ValueError(f"unknown brick {color} {size}")
    others = [c for c in COLORS if c != color]
    for attempt in range(ATTEMPTS):
        rng = np.random.default_rng([seed, attempt])
        try:
            bricks = generate_scene(n_bricks=n_bricks, density=density, piled=piled,
                                    seed=int(rng.integers(2**31)))
        except ValueError:  # the packer gave up on this seed: try another
            continue
        fits = [i for i, b in enumerate(bricks)
                if b.size == size and (covering(bricks, i) > 0) == buried]
        if not fits:
            continue
        k = fits[int(rng.integers(len(fits)))]
        out = [replace(b, color=others[int(rng.integers(len(others)))])
               if i != k and b.color == color and b.size == size else b
               for i, b in enumerate(bricks)]
        out[k] = replace(out[k], color=color)
        return out, k
    raise ValueError(f"no scene of {n_bricks} bricks at {density} bricks/m² with a "
                     f"{'buried' if buried else 'free'} {size} after {ATTEMPTS} tries")
