"""The contextual search's moves on a three-row shelf: placements into the second depth row,
and the push that is the relocate's fallback."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from truth_belief import run

from bt_clutter.geometry.shelf import rects_overlap
from bt_clutter.geometry.shelf_moves import HANDS, pick_rects
from bt_clutter.perception.contextual import contextual_perception
from bt_clutter.primitive import PrimitiveFailure
from bt_clutter.primitives import contextual_shelf
from bt_clutter.primitives._pick_place import PickPlaceParams
from bt_clutter.primitives.contextual_shelf import ShelfPush, ShelfRelocate
from bt_clutter.primitives.push import PushParams
from bt_clutter.sim.shelf_categories import REACH_ROWS, make_contextual_shelf

pytestmark = pytest.mark.sim


def test_an_object_from_the_front_row_is_placed_in_the_second_row_and_seen_there() -> None:
    world = make_contextual_shelf(None, 0, rows=3, objects=5, depth=1)
    try:
        belief = contextual_perception(world.observe(), None, rng=np.random.default_rng(0))
        state = belief.state
        # the planner may put objects into both reachable rows (4 x 2 of the 12 cells)
        assert REACH_ROWS == 2 and state.placeable == frozenset(range(8))
        free = [state.cell(i) for i in state.visible_free() if state.cell(i)[0] == 1]
        front = [state.cell(i) for i in state.visible_objects()
                 if state.cell(i)[0] == 0 and state.occupants[i] != "target"]
        assert free and front, "this scene has a front object and a visible free second-row cell"
        relocate = ShelfRelocate()
        plan = relocate.plan(belief, [list(front[0]), list(free[0])], PickPlaceParams())
        outcome = run(relocate, world.robot, plan)
        assert outcome["cells"] == [list(front[0]), list(free[0])]
        after = contextual_perception(world.observe(), belief, rng=np.random.default_rng(1))
        seen_at = {after.state.cell(i) for i, label in after.state.occupants.items()
                   if label == plan.label}
        assert seen_at == {free[0]}  # perception finds it in the second-row cell
        m = world.metrics()
        assert m["knocked_over"] == 0 and m["shelf_collisions"] == 0 and m["dropped_objects"] == 0
    finally:
        world.close()


def test_reach_rows_one_keeps_the_front_row_only() -> None:
    world = make_contextual_shelf(None, 0, rows=3, objects=5, depth=1, reach_rows=1)
    try:
        belief = contextual_perception(world.observe(), None, rng=np.random.default_rng(0))
        assert belief.state.placeable == frozenset(range(4))
        # The robot's reach model: the level hand grasps from the front row only, so a move
        # into the second row is the pitched hand's; a model that reached deeper would say so.
        assert belief.level_rows == 1
        assert contextual_shelf.deep_move(belief, (1, 0), None)
        assert contextual_shelf.hands_for_row(belief, 1) == HANDS[1:]
        deeper = replace(belief, level_rows=2)
        assert not contextual_shelf.deep_move(deeper, (1, 0), None)
        assert contextual_shelf.hands_for_row(deeper, 1) == HANDS
    finally:
        world.close()
    with pytest.raises(ValueError, match="reach_rows=3"):
        make_contextual_shelf(None, 0, rows=3, objects=5, depth=1, reach_rows=3)


def test_the_push_fallback_slides_an_object_sideways_into_the_next_cell(monkeypatch) -> None:
    world = make_contextual_shelf(None, 0, rows=3, objects=5, depth=1)
    try:
        belief = contextual_perception(world.observe(), None, rng=np.random.default_rng(0))
        state = belief.state
        src, dst = (0, 3), (0, 2)
        assert state.occupants.get(state.index(src)) not in (None, "target")
        assert state.index(dst) in state.visible_free()
        push = ShelfPush()
        # the gripper holds this 5.4 cm object, so it is not pushed...
        with pytest.raises(PrimitiveFailure, match="not pushed"):
            push.plan(belief, [list(src), list(dst)], PushParams())
        # ...unless the gripper were narrower than it (every category's look is graspable)
        monkeypatch.setattr(contextual_shelf, "max_width", lambda params: 0.04)
        plan = push.plan(belief, [list(src), list(dst)], PushParams())
        outcome = run(push, world.robot, plan)
        assert outcome["kind"] == "push" and outcome["distance"] > 0.05
        after = contextual_perception(world.observe(), belief, rng=np.random.default_rng(1))
        assert {after.state.cell(i) for i, label in after.state.occupants.items()
                if label == plan.label} == {dst}
        m = world.metrics()
        assert m["knocked_over"] == 0 and m["shelf_collisions"] == 0
    finally:
        world.close()


def test_a_front_place_beside_a_hidden_cell_leaves_the_pitched_hand_a_path_into_it() -> None:
    """The hand's housing is wider than a column: a place at the edge of a front cell would
    block the pitched hand taking what stands in the next column's second row (found
    shuttling a front object between the two sides of an object it was to clear)."""
    world = make_contextual_shelf(None, 1, rows=3, objects=8, depth=1)
    try:
        belief = contextual_perception(world.observe(), None, rng=np.random.default_rng(0))
        state = belief.state
        # front cell [0, 2] is free; [1, 1] is hidden behind the object in [0, 1]
        assert state.index((0, 2)) in state.visible_free()
        assert state.index((1, 1)) in contextual_shelf.unknown_cells_behind(belief, (0, 2))
        ys = np.arange(0.03, 0.11, 0.01)  # footprint centres across cell [0, 2], 6 cm wide
        rects = np.stack([np.full_like(ys, 0.52), ys - 0.03, np.full_like(ys, 0.58), ys + 0.03],
                         axis=1)
        keeps = contextual_shelf.keeps_grasp_paths(belief, (0, 2), list(belief.shelf.objects),
                                                   rects)
        lo, hi = contextual_shelf.nominal_box(belief, state.index((1, 1)))
        path = pick_rects(HANDS[1], lo, hi)  # the pitched hand into [1, 1]
        blocks = rects_overlap(path, rects).any(axis=0)
        assert blocks.any() and not blocks.all()  # the edge towards column 1 blocks it
        assert not keeps[blocks].any() and keeps[~blocks].any()
        # and the place the relocate picks there is one that keeps it
        box = belief.boxes[state.occupants[state.index((0, 0))]]
        spot = contextual_shelf.place_in_cell(belief, (0, 2), box.hi - box.lo, moving=box)
        half = (box.hi - box.lo)[:2] / 2
        footprint = np.array([[spot[0] - half[0], spot[1] - half[1], spot[0] + half[0],
                               spot[1] + half[1]]])
        assert not rects_overlap(path, footprint).any()
    finally:
        world.close()
