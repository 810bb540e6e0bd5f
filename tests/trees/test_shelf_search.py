"""The shelf search tree end to end: a short search on the physics world."""

from __future__ import annotations

from pathlib import Path

import pytest

from bt_clutter.loader import load_tree
from bt_clutter.runner import run_tree

TREE = Path(__file__).resolve().parents[2] / "trees" / "shelf_search.yaml"


def test_the_tree_validates_and_shares_the_horizon_subtree():
    loaded = load_tree(TREE)
    names = [b.name for b in loaded.root.iterate()]
    assert "plan ready or a longer horizon" in names and "increase horizon" in names
    assert loaded.world_type == "shelf"


@pytest.mark.sim
def test_a_short_search_finds_the_target():
    summary = run_tree(TREE, seed=0, world_params={"objects": 3, "target_depth": 1},
                       params={"k_t": 5000})
    m = summary["metrics"]
    assert summary["status"] == "success", summary["reason"]
    assert m["target_found"]  # ground truth agrees with perception
    assert 1 <= m["relocations"] + m["pushes"] + m["removals"] <= 4
    assert m["plans_h1"] >= 1 and m["planning_ms"] > 0
    assert m["dropped_objects"] == 0 and m["lost_objects"] == 0
    assert summary["real_time_factor"] > 1


@pytest.mark.sim
def test_target_in_view_needs_no_move():
    summary = run_tree(TREE, seed=1, world_params={"objects": 2, "target_depth": 0, "hidden": 0})
    assert summary["status"] == "success"
    m = summary["metrics"]
    assert m["relocations"] + m["pushes"] + m["removals"] == 0


@pytest.mark.sim
def test_a_target_behind_two_objects_is_found():
    """The second row is within reach: the juice box in front and the can behind it both
    move (the can's grasp target is 0.63 m deep), and the salt shaker in the third row
    comes into view."""
    from bt_clutter.sim.shelf_scenes import make_object, make_target

    scene = [make_object("juice_box", "blue", 0.555, -0.038),
             make_object("can", "yellow", 0.645, -0.044), make_target(0.735, -0.05)]
    for tray in (True, False):  # removes to the holding tray, or the thesis' pick / push
        summary = run_tree(TREE, scene=scene, seed=0, params={"k_t": 5000, "tray": tray})
        m = summary["metrics"]
        assert summary["status"] == "success", (tray, summary["reason"])
        assert m["target_found"] and m["moved_objects"] == 2
        assert m["relocations"] + m["pushes"] + m["removals"] <= 3
        assert m["shelf_collisions"] == 0 and m["dropped_objects"] == 0 and m["knocked_over"] == 0
        if tray:  # nothing else reveals as much: both go to the tray, walling nothing in
            assert m["removals"] == 2 and m["on_tray"] == 2, m
        else:
            assert m["removals"] == 0


@pytest.mark.sim
@pytest.mark.slow
def test_decoys_of_the_target_colour_do_not_end_the_search():
    """trees/shelves/decoy.yaml: a red tea box in plain view and a low red box hidden; the
    search moves until the real target shows (a decoy taken for it would stop it at once,
    with the target still hidden)."""
    scene = TREE.parent / "shelves" / "decoy.yaml"
    summary = run_tree(TREE, scene=scene, seed=0)
    m = summary["metrics"]
    assert summary["status"] == "success", summary["reason"]
    assert summary["scene"] == "decoy"
    assert m["target_found"]  # the ground truth: the real target is in view
    assert m["relocations"] + m["pushes"] + m["removals"] >= 1
    assert m["knocked_over"] == 0 and m["dropped_objects"] == 0
