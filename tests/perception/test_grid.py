"""Grid perception: beliefs accumulate views and hold nothing unseen."""

from __future__ import annotations

import numpy as np

from bt_clutter.beliefs.grid import GridView
from bt_clutter.perception.grid import CellState, grid_perception
from bt_clutter.sim.grid_file import GridSpec
from bt_clutter.sim.grid_world import GridWorld


def test_belief_never_contains_unseen_cells() -> None:
    w = GridWorld(GridSpec(3, 3, ((0, 0), (1, 1), (2, 2), (2, 0))))
    b = grid_perception(w.observe(), None)
    unseen = ~w.seen
    assert np.all(b.state[unseen] == CellState.UNKNOWN)
    assert b.unknown_count == int(unseen.sum())
    assert b.visible_objects() == [(0, 0), (1, 1), (2, 2)]
    assert (2, 0) not in b.labels


def test_knowledge_is_kept_behind_a_placed_object() -> None:
    w = GridWorld(GridSpec(3, 2, ((0, 0),)))
    b = grid_perception(w.observe(), None)
    w.robot.move((0, 0), (0, 1), 1.0)
    b = grid_perception(w.observe(), b)
    # column 1 is now hidden behind the moved object but stays known free
    assert b.state[1, 1] == CellState.FREE and b.state[2, 1] == CellState.FREE
    assert b.explored and b.observations == 2
    assert b.labels == {(0, 1): "obj0"}


def test_own_move_forward_in_a_column_frees_the_hidden_cell() -> None:
    view = GridView(3, 1, frozenset({(0, 0)}), {(1, 0): "a"})
    b = grid_perception(view, None)
    after = GridView(3, 1, frozenset(), {(0, 0): "a"}, moved=(((1, 0), (0, 0)),))
    b2 = grid_perception(after, b)
    assert b2.state[1, 0] == CellState.FREE and b2.state[0, 0] == CellState.OCCUPIED
    assert b2.find("a") == (0, 0)
    assert b.state[0, 0] == CellState.FREE  # the previous belief is not mutated


def test_reset_forgets_and_render() -> None:
    view = GridView(2, 1, frozenset(), {(0, 0): "target"})
    b = grid_perception(view, None)
    assert b.render() == "?\nT"
    assert grid_perception(view, b, reset=True).observations == 1
