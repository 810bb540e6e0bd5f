"""Scenes for finding one brick (sim.find_scenes) and its ground-truth metrics (sim.find_metrics)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from bt_clutter.domain.duplo import BRICK_HEIGHT, BrickSpec
from bt_clutter.sim.find_metrics import find_metrics
from bt_clutter.sim.find_scenes import covering, find_scene
from bt_clutter.sim.scene_geometry import validate_bricks


@pytest.mark.parametrize("buried", [True, False])
def test_one_described_brick_buried_or_not(buried):
    kw = {"n_bricks": 8, "density": 526.3, "piled": 2, "buried": buried}
    bricks, k = find_scene(**kw, seed=1)
    assert len(bricks) == 8 and validate_bricks(bricks) == []
    assert [i for i, b in enumerate(bricks) if (b.color, b.size) == ("red", "2x4")] == [k]
    assert (covering(bricks, k) > 0) == buried
    assert find_scene(**kw, seed=1) == (bricks, k)  # seeded


def test_covering_counts_the_bricks_resting_on_a_brick():
    below = BrickSpec("2x4", "red", 0.5, 0.0, BRICK_HEIGHT / 2)
    on = BrickSpec("2x2", "blue", 0.51, 0.0, 1.5 * BRICK_HEIGHT)
    beside = BrickSpec("2x2", "blue", 0.6, 0.0, BRICK_HEIGHT / 2)
    assert covering([below, on, beside], 0) == 1
    assert covering([below, beside], 0) == 0


def test_find_metrics_count_the_other_bricks_moved_and_binned():
    start = [BrickSpec("2x4", "red", 0.5, 0.0, 0.0096), BrickSpec("2x2", "blue", 0.6, 0.0, 0.0096),
             BrickSpec("2x2", "green", 0.7, 0.0, 0.0096), BrickSpec("2x2", "red", 0.4, 0.0, 0.0096)]
    now = [start[0], replace(start[1], x=0.605), replace(start[2], x=0.72), start[3]]
    m = find_metrics(start, now, ["bin:red", "table", "table", "bin:red"], "red", "2x4")
    assert m == {"described_bricks": 1, "found_and_binned": 1, "other_bricks_moved": 2,
                 "other_bricks_binned": 1}
    m = find_metrics(start, start, ["table"] * 4, "red", "2x4")
    assert m["found_and_binned"] == 0 and m["other_bricks_moved"] == 0
    # By size, the brick belongs in the 2x4 bin, not the red one.
    assert find_metrics(start, start, ["bin:red", "table", "table", "table"], "red", "2x4",
                        sort_by="size")["found_and_binned"] == 0
