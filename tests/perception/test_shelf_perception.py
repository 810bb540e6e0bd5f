"""Shelf perception (thesis 3.4.1 a-d) on rendered frames, checked against ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.shelf import ShelfBelief
from bt_clutter.domain.shelf import SHELF
from bt_clutter.perception.shelf import downsample, shelf_params
from bt_clutter.perception.shelf import perceive as shelf_perceive
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import make_object, make_target


def perceive(observation, previous=None):
    """The shelf pipeline with its parameters filled and the RANSAC seed of these tests."""
    return shelf_perceive(observation, previous, **shelf_params(seed=0))


def _perceive(objects) -> tuple[ShelfBelief, list]:
    with ShelfWorld(objects) as world:
        return perceive(world.observe()), world.truth_objects()


@pytest.mark.sim
def test_support_plane_and_planning_box():
    belief, _ = _perceive([make_object("can", "green", 0.55, 0.0), make_target(0.47, 0.2)])
    assert belief.support_z == pytest.approx(SHELF.support_z, abs=0.003)
    assert abs(belief.plane[2]) > 0.999
    # The planning box is the support's extent: inside the shelf, nearly all of it.
    assert belief.box_lo[0] >= SHELF.front_x - 1e-6 and belief.box_hi[0] <= SHELF.back_x
    assert belief.box_hi[1] - belief.box_lo[1] > 2 * SHELF.half_width - 0.04
    assert belief.box_hi[0] - belief.box_lo[0] > SHELF.depth - 0.06


@pytest.mark.sim
def test_boxes_of_objects_in_view_match_the_truth():
    objects = [make_object("tea_box", "blue", 0.56, -0.18), make_object("can", "green", 0.55, 0.0),
               make_object("cereal_box", "yellow", 0.57, 0.19), make_target(0.48, 0.09, 0.3)]
    belief, truth = _perceive(objects)
    assert len(belief.objects) == 3
    for spec in truth[:3]:
        hx, hy = spec.half_extents_xy()
        box = min(belief.objects, key=lambda o: np.linalg.norm(o.center[:2] - [spec.x, spec.y]))
        assert box.lo[0] == pytest.approx(spec.x - hx, abs=0.01)  # the front face is seen
        assert box.center[1] == pytest.approx(spec.y, abs=0.01)
        assert box.width == pytest.approx(2 * hy, abs=0.012)
        assert box.hi[2] == pytest.approx(SHELF.support_z + spec.height, abs=0.01)
        assert not box.occluded
    # The target stands in plain view: identified by its colour and size only.
    assert belief.target is not None
    assert belief.target.center[:2] == pytest.approx([truth[3].x, truth[3].y], abs=0.025)


@pytest.mark.sim
def test_hidden_target_is_not_seen_and_occluded_objects_reach_down_to_the_support():
    objects = [make_object("can", "green", 0.55, 0.0),            # short, in front
               make_object("bottle", "blue", 0.66, 0.0),          # tall, behind it: only its top shows
               make_target(0.68, 0.0)]                            # behind both
    belief, _ = _perceive(objects)
    assert belief.target is None
    behind = max(belief.objects, key=lambda o: o.center[0])
    assert behind.occluded
    assert behind.lo[2] == pytest.approx(belief.support_z)
    assert behind.measured_lo[2] > belief.support_z + 0.05


@pytest.mark.sim
def test_shallow_clusters_get_extra_depth():
    # A 21 cm bottle is taller than the camera sees over: only its front half shows.
    belief, truth = _perceive([make_object("bottle", "purple", 0.56, 0.0), make_target(0.47, 0.2)])
    box = belief.objects[0]
    assert box.measured_hi[0] - box.measured_lo[0] < 0.045
    assert box.deepened and box.hi[0] - box.lo[0] == pytest.approx(0.065)


def test_downsampling_is_deterministic_and_averages():
    pts = np.array([[0.001, 0.001, 0.001], [0.003, 0.002, 0.004], [0.011, 0.0, 0.0]])
    cols = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    out, out_c, counts = downsample(pts, cols, 0.005)
    assert counts.tolist() == [2, 1]
    assert out[0] == pytest.approx([0.002, 0.0015, 0.0025])
    assert out_c[0] == pytest.approx([0.5, 0.5, 0.0])


@pytest.mark.sim
def test_the_voxel_grid_is_fixed_by_the_first_observation():
    with ShelfWorld([make_object("can", "green", 0.55, 0.0), make_target(0.65, 0.0)]) as world:
        first = perceive(world.observe())
        second = perceive(world.observe(), first)
        assert second.voxels is not None and first.voxels is not None
        assert second.voxels.grid == first.voxels.grid
        assert (second.voxels.seen_free >= first.voxels.seen_free).all()
