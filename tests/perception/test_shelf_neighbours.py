"""Shelf perception on rendered frames: same-coloured neighbours come apart, decoys of the
target's colour and another height are objects, not the target."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.benchmarks.separation import placement, separated
from bt_clutter.perception.shelf import perceive, shelf_params
from bt_clutter.shipped import trees_dir
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scene_file import load_shelf_scene
from bt_clutter.sim.shelf_scenes import make_object, make_target


def _perceive(objects):
    with ShelfWorld(objects, settle_time=0.0) as world:
        return perceive(world.observe(), **shelf_params(seed=0))


@pytest.mark.sim
@pytest.mark.parametrize("arrangement", ["front-behind", "side-by-side"])
@pytest.mark.parametrize("box", ["tea_box", "juice_box"])
def test_same_coloured_box_and_can_15_mm_apart_are_two_objects(arrangement, box):
    pair = placement(arrangement, 0.015, seed=0, frame=1, box=box)
    belief = _perceive([*pair, make_target(0.74, 0.3)])
    assert separated(belief.objects, pair), [(o.measured_lo, o.measured_hi) for o in belief.objects]
    # Without the split the two are one cluster: the figure is the splitter's.
    with ShelfWorld([*pair, make_target(0.74, 0.3)], settle_time=0.0) as world:
        merged = perceive(world.observe(), **shelf_params(
            seed=0, split_gap=1.0, split_step=1.0, max_object_length=10.0))
    assert len(merged.objects) == 1


@pytest.mark.sim
def test_decoys_of_the_target_colour_are_objects_and_the_target_is_still_found():
    decoys = [make_object("tea_box", "red", 0.55, 0.09, -0.1),   # 4 cm taller
              make_object("can", "red", 0.56, 0.22)]                  # 3 cm taller
    low = load_shelf_scene(trees_dir() / "shelves" / "decoy.yaml").objects[4]  # 4 cm lower
    hidden = _perceive([*decoys, low, make_object("can", "yellow", 0.55, -0.06),
                        make_target(0.65, -0.075)])
    assert hidden.target is None  # behind the can: none of the red objects is taken for it
    assert sum(o.color[0] > 2 * o.color[1] for o in hidden.objects) == 3
    seen = _perceive([*decoys, low, make_target(0.65, -0.075)])
    assert seen.target is not None
    assert seen.target.center[:2] == pytest.approx([0.65, -0.075], abs=0.02)
    assert len(seen.objects) == 3
    assert min(np.linalg.norm(o.center[:2] - seen.target.center[:2]) for o in seen.objects) > 0.05
