"""The grasp test's obstacle index against brute force: who owns each cloud point, and
which points of other objects lie near each brick."""

from __future__ import annotations

import numpy as np
from synthetic import make_belief, make_brick

from bt_clutter.geometry.grasp import NEAR_RADIUS, Obstacles


def test_owners_and_neighbourhoods_match_brute_force() -> None:
    bricks = [make_brick(0, "2x4", 0.50, 0.00, 0.3), make_brick(1, "2x2", 0.53, 0.04),
              make_brick(2, "2x2", 0.45, -0.05, 1.0, level=1), make_brick(3, "2x2", 0.70, 0.2)]
    fragments = np.random.default_rng(0).uniform([0.4, -0.1, 0.0], [0.6, 0.1, 0.04], (40, 3))
    belief = make_belief(bricks, extra=fragments)
    obstacles = Obstacles(belief)
    owner = np.concatenate([np.full(len(b.points), b.id) for b in bricks] + [np.full(40, -1)])
    assert np.array_equal(obstacles.owner, owner)
    for brick, near in zip(bricks, obstacles.around_each(bricks), strict=True):
        d = np.linalg.norm(belief.cloud[:, :2] - brick.centroid[:2], axis=1)
        want = belief.cloud[(d <= NEAR_RADIUS) & (owner != brick.id)]
        assert sorted(map(tuple, near)) == sorted(map(tuple, want))
        assert np.array_equal(near, obstacles.around(brick))
    assert len(obstacles.around_each(bricks)[3]) == 0  # alone at (0.70, 0.20)
