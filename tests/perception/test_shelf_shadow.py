"""The target seen in colour where the depth camera measured nothing (perception.shelf_shadow).

Each frame is rendered with perfect depth, then loses the depth of the chosen bodies'
pixels, as a projector shadow falling on them would leave it (its colour stays)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bt_clutter.perception.shelf import perceive, shelf_params
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import make_object, make_target

pytestmark = pytest.mark.sim


def shadowed(objects, dark: list[int], **params):
    """The belief of a frame of ``objects`` whose bodies ``dark`` (scene indices) have no
    depth, and the objects as simulated."""
    with ShelfWorld(objects) as world:
        frame, seg = world.observe_with_truth()
        bodies = world.truth_body_ids()
        truth = world.truth_objects()
    mask = np.isin(seg & ((1 << 24) - 1), [bodies[i] for i in dark])
    depth = np.array(frame.depth_buffer, dtype=np.float32)
    depth[mask] = np.nan
    frame = dataclasses.replace(frame, depth_buffer=depth)
    return perceive(frame, None, **shelf_params(seed=0, **params)), truth


def test_a_target_without_depth_is_seen_where_it_stands():
    belief, truth = shadowed([make_object("can", "green", 0.55, 0.15), make_target(0.66, -0.05)],
                             dark=[1])
    assert belief.target is not None and belief.target_colour_only
    t = truth[1]
    assert belief.target.lo[0] == pytest.approx(t.x - 0.02, abs=0.015)  # its front face
    assert belief.target.center[1] == pytest.approx(t.y, abs=0.01)
    assert belief.target.hi[2] - belief.support_z == pytest.approx(0.10, abs=0.006)
    blind, _ = shadowed([make_object("can", "green", 0.55, 0.15), make_target(0.66, -0.05)],
                        dark=[1], shadow_target=False)
    assert blind.target is None


def test_a_decoy_of_another_height_without_depth_is_not_the_target():
    """A red tea box (14 cm tall, the target 10 cm): its measured height tells it apart."""
    belief, _ = shadowed([make_object("tea_box", "red", 0.66, -0.05)], dark=[0])
    assert belief.target is None
    lenient, _ = shadowed([make_object("tea_box", "red", 0.66, -0.05)], dark=[0],
                          target_size_tolerance=0.05)
    assert lenient.target is not None  # it was its height that told it apart
    assert lenient.target.hi[2] - lenient.support_z == pytest.approx(0.14, abs=0.006)


def test_a_target_whose_foot_is_hidden_is_not_measured():
    """A can in front hides the target's lower part: where its lowest pixels meet the
    support is not where it stands, and the height measured there is too low; no pose
    is made up from what is left."""
    belief, _ = shadowed([make_object("can", "green", 0.55, -0.05), make_target(0.70, -0.05)],
                         dark=[1])
    assert belief.target is None


def test_a_target_a_frame_misses_is_remembered_until_its_place_shows_empty():
    """Seen, then hidden by a box put in front of it: the belief keeps the target where it
    was, marked remembered (its place shows neither it nor empty space, and the box does
    not stand on it). A frame that shows its place empty drops it."""
    can, target = make_object("can", "green", 0.55, 0.15), make_target(0.66, -0.05)
    params = shelf_params(seed=0)
    with ShelfWorld([can, target]) as world:
        seen = perceive(world.observe(), None, **params)
    assert seen.target is not None and not seen.target_remembered
    assert not seen.target_colour_only  # seen with depth
    with ShelfWorld([can, target, make_object("tea_box", "blue", 0.53, -0.05)]) as world:
        hidden = world.observe()
    kept = perceive(hidden, seen, **params)
    assert kept.target_remembered and kept.target is seen.target
    assert perceive(hidden, seen, **shelf_params(seed=0, remember_target=False)).target is None
    assert perceive(hidden, None, **params).target is None  # never seen: nothing to remember
    with ShelfWorld([can]) as world:  # the target gone: its place in plain view
        empty = world.observe()
    assert perceive(empty, seen, **params).target is None
