"""The find-brick trees: find one described brick, uncovering it if needed, into its bin."""

from __future__ import annotations

import pytest

from bt_clutter.domain.duplo import BRICK_HEIGHT, BrickSpec
from bt_clutter.loader import load_tree
from bt_clutter.runner import run_tree

H = BRICK_HEIGHT


def test_both_trees_load_with_the_description_passed_to_the_world():
    for name in ("find_brick", "find_brick_sort"):
        loaded = load_tree(name, params={"color": "blue", "size": "2x2"})
        assert loaded.world_type == "tabletop"
        assert loaded.world_params["find_color"] == "blue"
        assert loaded.world_params["find_size"] == "2x2"
    names = [b.name for b in load_tree("find_brick").root.iterate()]
    assert {"find_described", "choose_hiding_perturbation", "described_binned"} <= set(names)


@pytest.mark.sim
def test_a_buried_red_2x4_is_uncovered_and_binned_the_others_stay_out_of_the_bins():
    # The red 2x4 lies under a blue 2x2; a green 2x2 lies alone beside them.
    scene = [BrickSpec("2x4", "red", 0.50, 0.0, H / 2, 0.0),
             BrickSpec("2x2", "blue", 0.51, 0.0, 1.5 * H, 0.0),
             BrickSpec("2x2", "green", 0.50, 0.12, H / 2, 0.0)]
    summary = run_tree("find_brick", scene=scene, seed=0,
                       params={"color": "red", "size": "2x4"})
    m = summary["metrics"]
    assert summary["status"] == "success", summary["reason"]
    assert m["found_and_binned"] == 1 and m["binned_sensed"] == 1
    assert m["other_bricks_binned"] == 0  # the green one was pickable, and left alone
    assert m["spreads"] + m["tumbles"] >= 1 and m["pickup_attempts"] == 1
