"""The contextual search's moves on a three-row shelf: placements into the second depth row,
and the push that is the relocate's fallback."""

from __future__ import annotations

import numpy as np
import pytest
from truth_belief import run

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
