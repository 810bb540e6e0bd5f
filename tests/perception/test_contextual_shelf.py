"""The contextual belief on the shelf, from rendered depth, against the simulator's truth."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.search_state import CellStatus
from bt_clutter.domain.category_looks import LOOKS
from bt_clutter.perception.contextual import contextual_perception
from bt_clutter.perception.contextual_shelf import ObjectFeatures, front_roundness
from bt_clutter.primitives.shelf_categorize import (
    ShelfCategorize,
    ShelfCategorizeParams,
    classify,
    expected_roundness,
)
from bt_clutter.sim.shelf_categories import make_contextual_shelf, scene_cells


@pytest.mark.sim
@pytest.mark.parametrize("seed", [0, 5, 9])
def test_cells_come_from_the_voxel_belief_and_agree_with_the_truth(seed: int) -> None:
    world = make_contextual_shelf(None, seed, objects=6, depth=1)
    try:
        belief = contextual_perception(world.observe(), None, rng=np.random.default_rng(0))
    finally:
        world.close()
    truth = scene_cells(world.scene)
    target = tuple(world.scene.generate["target_cell"])
    state = belief.state
    for i in range(state.n_cells):
        cell = state.cell(i)
        if state.status[i] == CellStatus.FREE:
            assert cell not in truth, f"cell {cell} holds an object but was seen free"
        if state.status[i] == CellStatus.OCCUPIED:
            assert cell in truth and cell != target, f"no object (or the hidden target) at {cell}"
    # the camera sees each column up to its first object: that object is perceived there
    for c in range(4):
        first = next(((r, c) for r in range(2) if (r, c) in truth), None)
        if first is not None and first != target:
            assert state.status[state.index(first)] == CellStatus.OCCUPIED
    assert state.status[state.index(target)] == CellStatus.UNKNOWN  # hidden at depth 1
    assert not belief.contextual.target_visible
    assert abs(float(belief.contextual.p_y.sum()) - 1.0) < 1e-9
    # the categorizer on what the camera shows: right on these scenes
    visible = [i for i in state.visible_objects() if state.occupants[i] != "target"]
    plan = ShelfCategorize().plan(belief, [list(state.cell(i)) for i in visible], ShelfCategorizeParams())
    said = plan.categories
    assert {state.occupants[i]: truth[state.cell(i)] for i in visible} == said


def test_classify_uses_colour_size_and_shape_together() -> None:
    cats = list(LOOKS)
    for name, look in LOOKS.items():
        for color in look.colors:
            from bt_clutter.domain.shelf import SHELF_COLORS

            f = ObjectFeatures(tuple(0.75 * np.array(SHELF_COLORS[color])), look.size[1],
                               look.size[2], expected_roundness(look), 100)
            assert classify(f, cats) == name
    # a white cylinder is a bowl, a white box of the same height a plate: shape decides
    white = tuple(0.75 * np.array((0.90, 0.90, 0.88)))
    assert classify(ObjectFeatures(white, 0.062, 0.148, 0.0, 100), cats) == "Plates"
    assert classify(ObjectFeatures(white, 0.062, 0.148, 0.010, 100), cats) == "Bowls"


def test_front_roundness_tells_an_arc_from_a_line() -> None:
    y = np.linspace(-0.03, 0.03, 200)
    z = np.full_like(y, 0.7)
    arc = np.stack([0.5 - np.sqrt(0.031 ** 2 - y ** 2), y, z], 1)
    line = np.stack([0.5 + 0.1 * y, y, z], 1)
    pts = lambda p: np.vstack([p + [0, 0, dz] for dz in (-0.04, 0.0, 0.04)])  # noqa: E731
    assert front_roundness(pts(arc), 0.62) > 0.008
    assert front_roundness(pts(line), 0.62) < 0.001


def test_a_same_colour_pair_linked_across_rows_is_split_at_the_gap() -> None:
    from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief
    from bt_clutter.domain.front_cells import FrontCells
    from bt_clutter.perception.contextual_shelf import split_across_rows

    rng = np.random.default_rng(0)
    front = np.column_stack([rng.uniform(0.515, 0.575, 60), rng.uniform(0.03, 0.09, 60),
                             rng.uniform(0.63, 0.74, 60)])
    back = np.column_stack([rng.uniform(0.61, 0.67, 40), rng.uniform(0.04, 0.10, 40),
                            rng.uniform(0.70, 0.75, 40)])
    cloud = np.vstack([front, back])
    lo, hi = cloud.min(axis=0), cloud.max(axis=0)
    merged = ObjectBox(0, np.r_[lo[:2], 0.62], hi, lo, hi, np.array([0.1, 0.2, 0.6]), 100)
    belief = ShelfBelief(0.0, np.array([0, 0, 1, -0.62]), 0.62, np.zeros(3), np.ones(3),
                         np.zeros(3), [merged], cloud=cloud,
                         cloud_colors=np.tile([0.1, 0.2, 0.6], (100, 1)))
    cells = FrontCells(4, 2)
    split = split_across_rows(belief, cells)
    assert len(split.objects) == 2
    a, b = sorted(split.objects, key=lambda o: o.lo[0])
    assert cells.cell_of(*a.center[:2])[0] == 0 and cells.cell_of(*b.center[:2])[0] == 1
    assert a.hi[0] < b.lo[0] and b.occluded and b.lo[2] == 0.62
    assert {a.id, b.id} == {0, 1}
    # one object, no gap in its points: left alone
    one = ShelfBelief(0.0, belief.plane, 0.62, np.zeros(3), np.ones(3), np.zeros(3),
                      [merged], cloud=np.vstack([front, front + [0.05, 0, 0]]),
                      cloud_colors=np.tile([0.1, 0.2, 0.6], (120, 1)))
    assert split_across_rows(one, cells) is one
