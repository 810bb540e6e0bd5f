"""Categorized shelf scenes: the grid's Gibbs sampler over the shelf's cells, looks per category."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.domain.category_looks import LOOKS, SIZE_JITTER
from bt_clutter.domain.front_cells import FrontCells
from bt_clutter.sim.contextual_grid import sample_spec
from bt_clutter.sim.shelf_categories import categorized_scene, scene_cells
from bt_clutter.sim.shelf_scenes import cell_centers, validate_objects


def test_front_cells_are_the_generators_cells() -> None:
    for rows in (2, 3):
        cells = FrontCells(columns=4, rows=rows)
        np.testing.assert_allclose(cells.centers(), cell_centers(columns=4, rows=rows))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_scenes_are_the_mrf_samples_with_each_categorys_look(seed: int) -> None:
    model = default_context()
    scene = categorized_scene(model, columns=4, rows=2, objects=6, depth=1, seed=seed)
    again = categorized_scene(model, columns=4, rows=2, objects=6, depth=1, seed=seed)
    assert scene.objects == again.objects  # seeded
    # the same Gibbs sample as the contextual grid world's of that seed and shape
    spec = sample_spec(model, 2, 4, objects=6, depth=1, seed=seed)
    assert scene_cells(scene) == {c: o.category for c, o in spec.objects.items()}
    assert tuple(scene.generate["target_cell"]) == spec.target
    assert validate_objects(scene.objects) == []
    cells = FrontCells(4, 2)
    placed = {cells.cell_of(o.x, o.y): o for o in scene.objects}
    assert set(placed) == set(scene_cells(scene))  # every object stands in its cell
    for cell, o in placed.items():
        assert o.category == scene_cells(scene)[cell]
        if o.target:
            assert cell == spec.target and o.color == "red"
            continue
        look = LOOKS[o.category]
        assert o.shape == look.shape and o.color in look.colors
        assert np.all(np.abs(np.array(o.size) - np.array(look.size)) <= SIZE_JITTER + 1e-9)


def test_a_placement_that_cannot_stand_is_redrawn_from_the_mrf() -> None:
    # This seed's first Gibbs sample cannot stand on the shelf (found by the 50-scene
    # experiment); the scene is the next placement drawn from a seed derived from it.
    model = default_context()
    seed = 1935276166
    first = sample_spec(model, 2, 4, objects=6, depth=1, seed=seed)
    scene = categorized_scene(model, columns=4, rows=2, objects=6, depth=1, seed=seed)
    assert validate_objects(scene.objects) == []
    assert scene.generate["seed"] != seed
    assert scene_cells(scene) != {c: o.category for c, o in first.objects.items()} or \
        tuple(scene.generate["target_cell"]) != first.target
