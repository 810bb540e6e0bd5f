"""Brick ids follow the bricks across observations."""

from __future__ import annotations

from synthetic import make_brick

from bt_clutter.perception.tracking import match_ids


def test_ids_follow_moved_bricks_and_new_ones_get_fresh_ids():
    before = [make_brick(0, "2x2", 0.50, 0.0, color="red"),
              make_brick(1, "2x4", 0.55, 0.0, color="red"),
              make_brick(7, "2x2", 0.45, 0.05, color="blue")]
    # Perception numbers the new belief's bricks from 0 again, in another order.
    after = [make_brick(0, "2x4", 0.58, 0.02, color="red"),   # pushed 3.6 cm
             make_brick(1, "2x2", 0.45, 0.06, color="blue"),
             make_brick(2, "2x2", 0.40, -0.10, color="green"),  # uncovered
             make_brick(3, "2x2", 0.50, 0.0, color="yellow")]   # a colour never near
    m = match_ids(before, after, next_id=8)
    assert m.ids == [1, 7, 8, 9]
    assert m.next_id == 10


def test_colour_gates_and_the_assignment_is_one_to_one():
    before = [make_brick(3, "2x2", 0.50, 0.0, color="red"),
              make_brick(4, "2x2", 0.54, 0.0, color="red")]
    # Both moved 3 cm to +x: greedy nearest would give id 4 twice.
    after = [make_brick(0, "2x2", 0.53, 0.0, color="red"),
             make_brick(1, "2x2", 0.57, 0.0, color="red")]
    assert match_ids(before, after).ids == [3, 4]
    far = [make_brick(0, "2x2", 0.70, 0.0, color="red")]
    assert match_ids(before, far).ids == [5]
