"""The shelf's voxel belief against the simulator's ground truth, on rendered scenes."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from bt_clutter.beliefs.shelf import FREE, HIDDEN, OCCUPIED, VoxelGrid
from bt_clutter.domain.shelf import SHELF
from bt_clutter.perception.voxels import carve_free, missing_lower_bound, update_voxels
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import generate_shelf_scene

pytestmark = pytest.mark.sim

GRID = VoxelGrid.from_bounds((SHELF.front_x, SHELF.center_y - SHELF.half_width, SHELF.support_z),
                             (SHELF.back_x, SHELF.center_y + SHELF.half_width,
                              SHELF.support_z + 0.12), 0.01)
# 27 points spread through each voxel (corners inset a hair): a free voxel holds none of them.
_OFFSETS = np.stack(np.meshgrid(*[np.linspace(-0.49, 0.49, 3)] * 3, indexing="ij"),
                    -1).reshape(-1, 3) * GRID.size


def _truly_empty(world: ShelfWorld, voxels: np.ndarray) -> np.ndarray:
    pts = (GRID.centers()[voxels][:, None, :] + _OFFSETS[None]).reshape(-1, 3)
    return ~world.truth_contains(pts).reshape(len(voxels), -1).any(axis=1)


def _visible(world: ShelfWorld, voxels: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """Voxels whose centre the camera sees (a pybullet ray cast from the eye hits nothing)."""
    targets = GRID.centers()[voxels]
    hits = []
    for i in range(0, len(targets), 8000):  # pybullet's batch limit
        chunk = targets[i:i + 8000]
        hits += p.rayTestBatch([eye.tolist()] * len(chunk), chunk.tolist(),
                               physicsClientId=world.client)
    return np.array([h[0] < 0 for h in hits])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_free_voxels_are_truly_free_and_objects_never_free(seed):
    with ShelfWorld(generate_shelf_scene(n_objects=5, target_depth=1, seed=seed)) as world:
        free = carve_free(GRID, world.observe())
        assert free.sum() > 2000  # the camera sees much of the shelf empty
        assert _truly_empty(world, np.flatnonzero(free)).all()
        occupied = world.truth_contains(GRID.centers())
        assert occupied.sum() > 500
        assert not (free & occupied).any()


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_a_noisy_camera_carves_no_false_free_voxel(seed):
    """Kinect-class depth (shadows, dropouts, noise): a missing pixel counts at a lower
    bound of its depth, and still no voxel of an object is carved free."""
    scene = generate_shelf_scene(n_objects=4 + seed % 3, target_depth=1 + seed % 2, seed=seed)
    with ShelfWorld(scene, depth_noise="kinect", seed=seed) as world:
        frame = world.observe()
        assert np.isnan(frame.depth_buffer).mean() > 0.005  # shadows and dropouts
        free = carve_free(GRID, frame)
        assert _truly_empty(world, np.flatnonzero(free)).all()
        perfect = carve_free(GRID, world.truth_render()[0])
        assert free.sum() > 0.8 * perfect.sum()


def test_missing_pixels_count_at_the_nearest_depth_ending_their_run():
    z = np.full((5, 8), 0.9)
    z[:, 5:] = 0.5                    # an occluder on the right
    z[:, 2:5] = np.nan                # its shadow on the background
    bound = missing_lower_bound(z)
    assert np.allclose(bound[:, 2:5], 0.5)  # behind the occluder's depth at least
    assert np.array_equal(bound[:, :2], z[:, :2]) and np.array_equal(bound[:, 5:], z[:, 5:])
    assert np.array_equal(missing_lower_bound(np.full((2, 2), 1.0)), np.full((2, 2), 1.0))


def test_most_voxels_the_camera_sees_are_carved():
    with ShelfWorld(generate_shelf_scene(n_objects=4, target_depth=1, seed=3)) as world:
        frame = world.observe()
        eye = np.linalg.inv(frame.view)[:3, 3]
        free = carve_free(GRID, frame)
        above = np.flatnonzero(GRID.centers()[:, 2] > SHELF.support_z + GRID.size)  # not layer 0
        seen = above[_visible(world, above, eye)]
        carved = free[seen].mean()
        assert carved > 0.75, f"only {carved:.0%} of the voxels in view were carved free"


def test_knowledge_is_kept_across_moves():
    """Fig. 3.10l: space seen free behind an object that moves back in front of it stays free;
    space an object now stands in is occupied, not free."""
    scene = generate_shelf_scene(n_objects=2, target_depth=0, hidden=0, large=0, seed=5)
    with ShelfWorld(scene) as world:
        mover = next(i for i, o in enumerate(scene.objects) if not o.target)
        spec = scene.objects[mover]
        start = world.observe()
        world.teleport_object(mover, spec.x, spec.y + 0.12)  # out of the way: seen behind it
        aside = world.observe()
        world.teleport_object(mover, spec.x, spec.y)  # back: hides that space again
        back = world.observe()

        def box_of(world_obj_index: int) -> tuple[np.ndarray, np.ndarray]:
            o = world.truth_objects()[world_obj_index]
            hx, hy = o.half_extents_xy()
            return (np.array([[o.x - hx, o.y - hy, SHELF.support_z]]),
                    np.array([[o.x + hx, o.y + hy, SHELF.support_z + o.height]]))

        b0 = update_voxels(None, GRID, start, *box_of(mover))
        world.teleport_object(mover, spec.x, spec.y + 0.12)
        b1 = update_voxels(b0, GRID, aside, *box_of(mover))
        world.teleport_object(mover, spec.x, spec.y)
        b2 = update_voxels(b1, GRID, back, *box_of(mover))
        fresh = update_voxels(None, GRID, back, *box_of(mover))
        st0, st2, fresh_st = b0.state, b2.state, fresh.state
        behind = (st0 == HIDDEN) & (b1.state == FREE)  # revealed while it stood aside
        assert behind.sum() > 100
        # Hidden again in the last frame, yet kept free; a fresh belief would not know.
        assert (st2[behind] != HIDDEN).all()
        assert (fresh_st[behind] == HIDDEN).mean() > 0.5
        # The object's own voxels are occupied where it stands now, never free.
        inside = GRID.in_boxes(*box_of(mover))
        assert (st2[inside] == OCCUPIED).all()
        assert _truly_empty(world, np.flatnonzero(st2 == FREE)).all()
