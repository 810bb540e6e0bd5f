"""Short end-to-end sorting episodes: both shipped trees on a small scene, real physics."""

from __future__ import annotations

from pathlib import Path

import pytest

from bt_clutter.domain.duplo import BrickSpec
from bt_clutter.loader import load_tree
from bt_clutter.runner import run_tree

TREES = Path(__file__).resolve().parents[2] / "trees"
Z = 0.0096  # a brick resting on the table

# Two isolated bricks and a touching pair of different colours (a cluttered region).
SCENE = [
    BrickSpec("2x2", "red", 0.42, -0.12, Z),
    BrickSpec("2x4", "blue", 0.58, 0.12, Z, yaw=0.4),
    BrickSpec("2x2", "green", 0.50, 0.0, Z),
    BrickSpec("2x4", "yellow", 0.50, 0.0335, Z),
]


@pytest.mark.parametrize("tree", sorted(p.name for p in TREES.glob("*.yaml")))
def test_shipped_trees_validate(tree):
    assert load_tree(TREES / tree).node_count > 3


@pytest.mark.sim
def test_thesis_manipulation_aided_sort_clears_a_small_scene():
    summary = run_tree(TREES / "sort_thesis.yaml", scene=SCENE, seed=1, max_ticks=3000)
    m = summary["metrics"]
    assert summary["status"] == "success", summary["reason"]
    assert m["objects"] == 4
    assert m["sorted_correctly"] == 4
    assert m["lost_objects"] == 0
    assert m["pickup_attempts"] >= 4
    assert m["spreads"] >= 1  # the thesis spreads the touching pair first
    assert summary["sim_time_s"] > 10  # the robot really moved, in simulated time


@pytest.mark.sim
def test_efficient_sort_picks_what_it_can_without_perturbing():
    # The touching pair is cluttered, but the 2x2 can be taken across its other
    # axis, and the 2x4 once the 2x2 is gone: no spread needed.
    summary = run_tree(TREES / "sort.yaml", scene=SCENE, seed=1, max_ticks=3000)
    m = summary["metrics"]
    assert summary["status"] == "success", summary["reason"]
    assert m["sorted_correctly"] == 4 and m["lost_objects"] == 0
    assert m["spreads"] == 0 and m["tumbles"] == 0
    assert m["manipulations"] == m["pickup_attempts"] == 4
    assert 0 < m["sim_time_per_sorted_brick"] < 12


@pytest.mark.sim
def test_efficient_sort_spreads_only_where_nothing_is_pickable():
    # Two 2x4 side by side, long sides touching: no grasp fits; one spread frees both.
    scene = [BrickSpec("2x4", "red", 0.50, 0.0, Z), BrickSpec("2x4", "blue", 0.50, 0.0322, Z),
             BrickSpec("2x2", "green", 0.42, -0.14, Z)]
    summary = run_tree(TREES / "sort.yaml", scene=scene, seed=1, max_ticks=3000)
    m = summary["metrics"]
    assert summary["status"] == "success", summary["reason"]
    assert m["sorted_correctly"] == 3 and m["failures"] == 0
    assert m["spreads"] == 1 and m["tumbles"] == 0


@pytest.mark.sim
def test_naive_sort_runs_to_a_clear_end_and_sorts_by_size():
    summary = run_tree(TREES / "naive_sort.yaml", scene=SCENE, seed=1, max_ticks=3000,
                       params={"sort_by": "size"})
    m = summary["metrics"]
    assert summary["status"] in ("success", "failure")
    assert summary["status"] == "success" or summary["reason"].startswith("no progress possible")
    assert m["sorted_correctly"] + m["misplaced"] + m["lost_objects"] + m["remaining_on_table"] \
        + m.get("in_transit", 0) == 4
    assert m["sorted_correctly"] >= 2
    assert "spreads" not in m and "tumbles" not in m  # the baseline never perturbs


def test_largest_clutter_counts_only_cluttered_and_piled_regions():
    from types import SimpleNamespace

    from bt_clutter.beliefs.table import RegionState
    from bt_clutter.tasks.sorting import largest_clutter

    def region(state, n):
        return SimpleNamespace(state=state, brick_ids=list(range(n)))

    assert largest_clutter([]) == 0
    assert largest_clutter([region(RegionState.UNCLUTTERED, 5)]) == 0
    assert largest_clutter([region(RegionState.PILED, 7), region(RegionState.CLUTTERED, 3),
                            region(RegionState.UNCLUTTERED, 9)]) == 7
