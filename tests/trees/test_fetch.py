"""The fetch tree end to end: search the shelf, clear the target's grasp path, take it to the
tray and check by sensing that the robot has it."""

from __future__ import annotations

from typing import Any

import pytest

from bt_clutter.loader import load_tree
from bt_clutter.runner import run_tree


def test_fetch_includes_the_shipped_search_and_keeps_a_tray_slot():
    loaded = load_tree("fetch")
    names = [b.name for b in loaded.root.iterate()]
    assert "search until the target is seen" in names
    assert "clear the target's grasp path" in names and "target_fetched" in names
    assert loaded.world_type == "shelf"


def fetched(summary: dict[str, Any]) -> dict[str, Any]:
    """The run's metrics, once it is checked that it fetched the target cleanly."""
    m = summary["metrics"]
    assert summary["status"] == "success", summary["reason"]
    assert m["target_fetched"] == 1  # what the robot sensed ...
    assert m["target_on_tray"] is True  # ... and the ground truth agrees
    assert m["dropped_objects"] == 0 and m["knocked_over"] == 0
    return m


@pytest.mark.sim
@pytest.mark.slow
def test_seed_1_fetches_the_target_to_the_tray():
    summary = run_tree("fetch", seed=1)
    m = fetched(summary)
    assert m["removals"] >= 1
    # the search saw the target first, before the clearing moves and the target's remove
    moves = sum(summary["primitives"][s]["executions"]
                for s in ("relocate", "push", "remove", "replace"))
    assert m["target_seen"] == 1 and 0 <= m["moves_when_seen"] < moves


@pytest.mark.sim
@pytest.mark.slow
def test_seed_6_moves_a_third_object_to_make_room_then_fetches():
    # The target by the -Y wall behind a box too wide to grasp, a graspable box where that
    # one has to be pushed: one move alone (the push) cannot clear the hand's path, so
    # the clearing moves another object first (two moves ahead), then pushes.
    m = fetched(run_tree("fetch", seed=6))
    assert m["clearance_plans"] >= 2  # the third object's move, then the push(es)
