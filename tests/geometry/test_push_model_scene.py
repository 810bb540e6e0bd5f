"""The simulation's batched geometry against the one-body formulas it replaces, bit for bit
(the push model ranks candidates by exact counts: a drifting bit could flip a choice)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bt_clutter.geometry.push_model import (
    CONTACT_GAP,
    HEIGHT_OVERLAP,
    REST_TOLERANCE,
    Body,
    Push,
    _grid,
    _inside,
    _Scene,
    rect_gaps,
    simulate,
)

H = 0.0192


def random_scene(seed: int, n: int = 14) -> _Scene:
    """Bricks scattered over a small patch, some a layer up, so that they touch and rest."""
    rng = np.random.default_rng(seed)
    bodies = []
    for i in range(n):
        level = int(rng.integers(0, 2))
        half = np.array([0.0318 if i % 3 == 0 else 0.0159, 0.0159])
        bodies.append(Body(i, rng.uniform(0.45, 0.55, 2), float(rng.uniform(-math.pi, math.pi)),
                           half, level * H, (level + 1) * H))
    return _Scene(bodies, 0.0)


def support_reference(scene: _Scene, i: int) -> float:
    """The share of body i's sample grid over a body whose top is at its bottom."""
    below = [j for j in range(len(scene.yaw)) if j != i
             and abs(scene.top[j] - scene.bottom[i]) <= REST_TOLERANCE]
    if not below:
        return 0.0
    pts = _grid(scene.xy[i], float(scene.yaw[i]), scene.half[i])
    held = np.zeros(len(pts), dtype=bool)
    for j in below:
        held |= _inside(pts, scene.xy[j], float(scene.yaw[j]), scene.half[j])
    return float(held.mean())


@pytest.mark.parametrize("seed", range(8))
def test_pushed_is_overlap_after_the_step_or_resting_on_top(seed: int) -> None:
    scene = random_scene(seed)
    delta = np.array([0.004, -0.001])
    movers, free = np.array([0, 3, 5]), np.array([1, 2, 4, 6, 7, 8, 9, 10, 11, 12, 13])
    got = scene.pushed(movers, free, delta)
    for row, i in enumerate(movers):
        gaps = rect_gaps(scene.xy[i] + delta, scene.yaw[i], scene.half[i],
                         scene.xy[free], scene.yaw[free], scene.half[free])
        heights = (np.minimum(scene.top[i], scene.top[free])
                   - np.maximum(scene.bottom[i], scene.bottom[free])) > HEIGHT_OVERLAP
        rests = ((np.abs(scene.bottom[free] - scene.top[i]) <= REST_TOLERANCE)
                 & _inside(scene.xy[free], scene.xy[i], float(scene.yaw[i]), scene.half[i]))
        assert np.array_equal(got[row], ((gaps < -CONTACT_GAP) & heights) | rests)


@pytest.mark.parametrize("seed", range(8))
def test_support_equals_the_sample_grid_over_the_bodies_below(seed: int) -> None:
    scene = random_scene(seed)
    for i in range(len(scene.yaw)):
        assert scene.support(i) == support_reference(scene, i)


def test_a_chain_is_driven_whatever_order_its_links_are_found_in() -> None:
    # A fan of bricks touching the pushed one and each other, and a rider on the last:
    # every one moves with the pusher, and the brick off to the side does not.
    half = np.array([0.0159, 0.0159])
    row = [Body(i, np.array([0.50 + 0.0315 * i, 0.0]), 0.0, half, 0.0, H) for i in range(4)]
    rider = Body(4, np.array([0.5945, 0.0]), 0.0, half, H, 2 * H)
    aside = Body(5, np.array([0.50, 0.05]), 0.0, half, 0.0, H)
    after = simulate([*row, rider, aside], [Push(np.array([0.48, 0.0]), np.array([0.52, 0.0]),
                                                 z=0.005)])
    shifts = [float(b.xy[0] - a.xy[0]) for a, b in zip([*row, rider, aside], after, strict=True)]
    assert all(s > 0.02 for s in shifts[:5]) and shifts[5] == 0.0
