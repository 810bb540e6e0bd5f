"""Contextual perception: views fold into the search state and the MRF belief."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.contextual_pictures import action_image, heat_image, knowledge_image
from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.cooccurrence.view import ContextualView
from bt_clutter.perception.contextual import ContextualGridBelief, contextual_perception
from bt_clutter.perception.grid import CellState, GridBelief
from bt_clutter.primitives._search import GridActionParams
from bt_clutter.primitives.grid_relocate import GridRelocate
from bt_clutter.registry import default_registry
from bt_clutter.sim.contextual_grid import ContextualGridSpec, ContextualGridWorld

MODEL = default_context()


def world() -> ContextualGridWorld:
    spec = ContextualGridSpec.from_layout(MODEL, ["4 . .", "5 . 2", "4 1 ."], target=(1, 0))
    return ContextualGridWorld(spec, MODEL)


def test_registered_pipeline() -> None:
    assert default_registry().get("perception", "contextual").target is contextual_perception


def test_first_view_belief() -> None:
    b = contextual_perception(world().observe(), None)
    assert isinstance(b, GridBelief) and isinstance(b, ContextualGridBelief)
    assert b.state[0, 2] == CellState.FREE and b.state[2, 0] == CellState.UNKNOWN
    cb = b.contextual
    assert cb.state.target_category == MODEL.state_of("Breakfast Drinks")
    assert cb.state.unseen_cells() == [3, 4, 6, 7, 8]
    assert cb.p_y.sum() == pytest.approx(1.0) and cb.p_y[[0, 1, 2, 5]].sum() == 0
    assert 0 < cb.entropy <= np.log(5) + 1e-9


def test_moves_hold_and_categories_update_the_belief() -> None:
    w = world()
    b = contextual_perception(w.observe(), None)
    # the landed grid.relocate plans on the contextual belief unchanged
    plan = GridRelocate().plan(b, [[0, 1], [0, 2]], GridActionParams())
    for _ in GridRelocate().execute(w.robot, plan):
        pass
    b = contextual_perception(w.observe(), b)
    s = b.contextual.state
    label = w.objects[(0, 2)].label
    assert s.objects[label].origin == 1 and s.objects[label].cell == 2
    assert s.evidence().known.get(1) is None  # (0, 1) held an object originally
    b2 = b.with_categories({label: "Mugs & Glasses"})
    assert b2.contextual.state.objects[label].category == MODEL.state_of("Mugs & Glasses")
    assert b2.contextual.entropy != pytest.approx(b.contextual.entropy)
    w.robot.remove((0, 0), 1.0)
    b3 = contextual_perception(w.observe(), b2)
    assert b3.contextual.target_visible and b3.find("target") == (1, 0)
    assert b3.contextual.state.held == w.held.label


def test_unknown_target_category_is_an_error() -> None:
    v = ContextualView(1, 1, frozenset({(0, 0)}), {}, target_category="Cutlery")
    with pytest.raises(ValueError, match="not in the context"):
        contextual_perception(v, None)


def test_pictures() -> None:
    b = contextual_perception(world().observe(), None).contextual
    img = knowledge_image(b)
    assert img.shape == (72, 72, 3)
    heat = heat_image(b.p_y, 3, 3)
    assert heat.shape == (72, 72, 3)
    # the likeliest cell is the brightest
    r, c = divmod(int(np.argmax(b.p_y)), 3)
    cell = heat[(2 - r) * 24 + 12, c * 24 + 12]
    assert int(cell.sum()) == max(int(heat[y * 24 + 12, x * 24 + 12].sum())
                                  for y in range(3) for x in range(3))
    drawn = action_image(b, "relocate", (0, 2))
    assert not np.array_equal(drawn, img) and np.array_equal(drawn[30:42, 30:42], img[30:42, 30:42])
