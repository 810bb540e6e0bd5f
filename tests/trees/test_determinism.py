"""Same seed, same episode: a short sorting run repeated tick for tick."""

from __future__ import annotations

from pathlib import Path

import pytest

from bt_clutter.domain.duplo import BrickSpec
from bt_clutter.runner import run_tree

pytestmark = pytest.mark.sim

TREES = Path(__file__).resolve().parents[2] / "trees"
SCENE = [
    BrickSpec("2x2", "red", 0.45, -0.05, 0.0096),
    BrickSpec("2x4", "blue", 0.45, -0.0165, 0.0096),
    BrickSpec("2x2", "green", 0.45, -0.03, 0.0288),  # on top: a small pile
]


def test_same_seed_same_sorting_episode():
    runs = [run_tree(TREES / "sort.yaml", scene=SCENE, seed=7, max_ticks=1200) for _ in range(2)]
    for run in runs:
        run["metrics"].pop("wall_time_s")
    keys = ("status", "reason", "ticks", "sim_time_s", "metrics", "primitives")
    assert [runs[0][k] for k in keys] == [runs[1][k] for k in keys]
    assert runs[0]["metrics"]["manipulations"] >= 2  # it really did something
