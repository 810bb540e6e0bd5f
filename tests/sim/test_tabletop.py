"""The pybullet tabletop world: spawning, bins, ground-truth metrics, robustness, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bt_clutter import registry
from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.contracts import ArmRobot, World
from bt_clutter.domain.duplo import BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.domain.tabletop import TABLE_TOP_Z
from bt_clutter.sim.layout import WORKSPACE_MAX
from bt_clutter.sim.tabletop import PHYSICS_DT, TabletopWorld, make_tabletop

pytestmark = pytest.mark.sim

H = BRICK_SIZES["2x2"][2]
SCENE = [
    BrickSpec("2x2", "red", 0.45, 0.10, H / 2, 0.3),
    BrickSpec("2x4", "blue", 0.55, -0.08, H / 2, 1.0),
    BrickSpec("2x2", "green", 0.50, 0.00, H / 2, 0.0),
    BrickSpec("2x2", "yellow", 0.50, 0.00, 1.5 * H, 0.4),  # on the green one
]


@pytest.fixture()
def world():
    w = TabletopWorld(SCENE, sort_by="color")
    yield w
    w.close()


class _Recorder:
    enabled = True

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        def log(path, *args, **kwargs):
            self.calls.append((name, path, args, kwargs))
        return log


def test_is_a_world_with_clock_robot_bins(world):
    assert isinstance(world, World)
    assert isinstance(world.robot, ArmRobot)
    assert world.clock.now == 0.0
    assert world.robot is not None
    assert set(world.bins) == set(COLORS)
    assert world.robot.bins.keys() == world.bins.keys()
    assert world.robot.sort_by == "color"
    for pos in world.bins.values():
        assert pos.shape == (3,) and pos[2] > TABLE_TOP_Z + 0.1


def test_bricks_spawn_at_their_spec_poses(world):
    for spec, got in zip(SCENE, world.truth_bricks(), strict=True):
        assert math.dist((spec.x, spec.y, spec.z), (got.x, got.y, got.z)) < 0.002
        dyaw = (got.yaw - spec.yaw + math.pi / 2) % math.pi - math.pi / 2
        assert abs(dyaw) < 0.02
    m = world.metrics()
    assert m["objects"] == 4 and m["remaining_on_table"] == 4
    assert m["sorted_correctly"] == m["misplaced"] == m["lost_objects"] == 0
    assert m["pickup_attempts"] == m["empty_grasps"] == m["double_grasps"] == 0


def test_physics_steps_advance_the_clock(world):
    world.step(0.5)
    assert world.clock.now == pytest.approx(0.5, abs=PHYSICS_DT)


def _awake(world):
    import pybullet as p

    return [any(p.getBaseVelocity(b.body, physicsClientId=world.client)[0]) for b in world._bricks]


def test_resting_bricks_stay_awake_for_bullets_own_rule_by_default():
    w = TabletopWorld([BrickSpec("2x2", "red", 0.50, 0.0, 0.0096)], sort_by="color",
                      settle_time=0.0)
    try:
        w.step(0.6)
        assert _awake(w) == [True]
    finally:
        w.close()


def test_resting_bricks_fall_asleep_and_wake_when_touched():
    w = TabletopWorld([BrickSpec("2x2", "red", 0.50, 0.0, 0.0096)], sort_by="color",
                      settle_time=0.0, sleep_resting=True)
    try:
        w.step(0.6)  # settles within a few control ticks, then sleeps at once
        assert _awake(w) == [False]
        pos0 = w.truth_bricks()[0]
        robot = w.robot
        for _ in robot.transit_to((0.50, -0.06, 0.10), 0.0):
            pass
        # push it with the closed fingers: Bullet wakes it on contact and it moves
        for _ in robot.close_gripper(grasp=False):
            pass
        for _ in robot.move_to((0.50, -0.06, TABLE_TOP_Z + 0.012), 0.0, speed=0.2):
            pass
        for _ in robot.move_to((0.50, 0.04, TABLE_TOP_Z + 0.012), 0.0, speed=0.1):
            pass
        moved = w.truth_bricks()[0]
        assert moved.y - pos0.y > 0.02
    finally:
        w.close()


def test_a_brick_settled_in_a_bin_is_frozen_there_and_still_counts():
    """freeze_sorted: a sorted brick stops costing physics."""
    import pybullet as p

    w = TabletopWorld([BrickSpec("2x2", "red", 0.50, 0.0, 0.0096),
                       BrickSpec("2x2", "red", 0.50, 0.10, 0.0096)], sort_by="color",
                      settle_time=0.0, freeze_sorted=True)
    try:
        red_bin = w.bins["red"]
        w.teleport_brick(0, (red_bin[0], red_bin[1], TABLE_TOP_Z + 0.05))
        w.step(0.3)  # still falling or bouncing: dynamic
        assert p.getDynamicsInfo(w._bricks[0].body, -1, physicsClientId=w.client)[0] > 0
        w.step(1.0)
        assert p.getDynamicsInfo(w._bricks[0].body, -1, physicsClientId=w.client)[0] == 0.0
        assert p.getDynamicsInfo(w._bricks[1].body, -1, physicsClientId=w.client)[0] > 0
        # a brick dropped on it lands on it and stays in the bin
        w.teleport_brick(1, (red_bin[0], red_bin[1], TABLE_TOP_Z + 0.08))
        w.step(1.5)
        assert w.truth_where() == ["bin:red", "bin:red"]
        assert w.metrics()["sorted_correctly"] == 2
    finally:
        w.close()


def test_by_default_a_brick_in_a_bin_stays_dynamic():
    import pybullet as p

    w = TabletopWorld([BrickSpec("2x2", "red", 0.50, 0.0, 0.0096)], sort_by="color",
                      settle_time=0.0)
    try:
        red_bin = w.bins["red"]
        w.teleport_brick(0, (red_bin[0], red_bin[1], TABLE_TOP_Z + 0.05))
        w.step(1.3)
        assert p.getDynamicsInfo(w._bricks[0].body, -1, physicsClientId=w.client)[0] > 0
        assert w.truth_where() == ["bin:red"]
    finally:
        w.close()


def test_bins_count_bricks_placed_in_them(world):
    red_bin = world.bins["red"]
    world.teleport_brick(0, (red_bin[0], red_bin[1], TABLE_TOP_Z + 0.03))  # red -> red bin
    blue_bin = world.bins["green"]
    world.teleport_brick(1, (blue_bin[0], blue_bin[1], TABLE_TOP_Z + 0.03), 0.0)  # blue -> green
    world.step(0.5)
    m = world.metrics()
    assert m["sorted_correctly"] == 1
    assert m["misplaced"] == 1
    assert m["remaining_on_table"] == 2
    assert world.truth_where()[:2] == ["bin:red", "bin:green"]


def test_sorting_by_size_builds_size_bins():
    w = TabletopWorld(SCENE[:2], sort_by="size")
    try:
        assert set(w.bins) == set(BRICK_SIZES)
        b = w.bins["2x4"]
        w.teleport_brick(1, (b[0], b[1], TABLE_TOP_Z + 0.03), 0.0)
        w.step(0.4)
        assert w.metrics()["sorted_correctly"] == 1
    finally:
        w.close()


def test_escaped_and_fallen_bricks_are_lost_and_the_episode_goes_on(world):
    world.teleport_brick(0, (WORKSPACE_MAX[0] + 0.5, 0.0, 0.3))  # flung out
    world.teleport_brick(1, (0.55, 0.60, 0.05))  # beside the table: falls to the floor
    world.step(1.5)
    m = world.metrics()
    assert m["lost_objects"] == 2
    assert m["remaining_on_table"] == 2
    # the thesis' failures (Table 2.1): empty grasps + double grasps + lost objects
    assert m["empty_grasps"] == m["double_grasps"] == 0 and m["failures"] == 2
    where = world.truth_where()
    assert where[0] == "lost" and where[1] == "lost"
    # lost bricks are parked, finite, and stay lost
    for b in world.truth_bricks()[:2]:
        assert np.all(np.isfinite([b.x, b.y, b.z]))
    world.step(0.3)
    assert world.metrics()["lost_objects"] == 2


def test_brick_too_far_on_the_table_is_lost(world):
    world.teleport_brick(0, (0.84, 0.38, TABLE_TOP_Z + H / 2))
    world.step(0.3)
    assert world.truth_where()[0] == "lost"


def test_occupancy_density_is_bricks_over_footprint_box(world):
    # the 4 bricks' footprints span roughly 0.45..0.58 x -0.11..0.12
    d = world.metrics()["occupancy_density"]
    assert 50 < d < 400


def test_observe_renders_the_head_camera(world):
    frame = world.observe()
    assert isinstance(frame, CameraFrame)
    assert frame.rgb.shape == (240, 320, 3)
    assert frame.stamp == world.clock.now
    # the folded robot stays (almost) out of view at home
    seg = world.camera.segmentation()
    assert (seg == world.robot.body).mean() < 0.02
    # every brick is visible
    for body in world.truth_body_ids():
        assert (seg == body).sum() > 20


def test_log_to_records_camera_and_truth(world):
    rec = _Recorder()
    world.observe()
    world.log_to(rec)
    paths = {c[1] for c in rec.calls}
    assert {"world/camera/rgb", "world/camera/depth", "world/truth/bricks"} <= paths
    depth = next(c for c in rec.calls if c[1] == "world/camera/depth")[2][0]
    assert depth.dtype == np.float32 and 0.3 < float(np.median(depth)) < 1.5
    # Truth boxes are the bricks' own boxes, turned by their yaw (not axis-aligned bounds).
    _, _, (centers, halves), kw = next(c for c in rec.calls if c[1] == "world/truth/bricks")
    blue = 1  # the 2x4 at yaw 1.0
    assert halves[blue] == pytest.approx([0.0318, 0.0159, 0.0096], abs=1e-4)
    qx, qy, qz, qw = kw["quaternions"][blue]
    assert 2 * math.atan2(qz, qw) == pytest.approx(1.0, abs=0.02)


def test_same_seed_same_run():
    def run():
        w = TabletopWorld(SCENE, seed=3)
        try:
            for _ in w.robot.transit_to((0.50, 0.0, 0.10), 0.0):
                pass
            for _ in w.robot.move_to((0.50, 0.0, 0.03), 0.0, speed=0.2):
                pass
            w.step(0.3)
            return np.array([[b.x, b.y, b.z, b.yaw] for b in w.truth_bricks()]), w.clock.now
        finally:
            w.close()

    a, ta = run()
    b, tb = run()
    assert ta == tb
    assert np.array_equal(a, b)


def test_registered_factory_takes_lists_none_and_sort_by():
    entry = registry.default_registry().get("world", "tabletop")
    assert entry is not None and entry.target is make_tabletop
    assert entry.params["sort_by"].choices == ("color", "size")
    w = entry.target(SCENE[:1], 0, sort_by="size")
    try:
        assert set(w.bins) == set(BRICK_SIZES) and w.sort_by == "size"
        assert w.metrics()["objects"] == 1
    finally:
        w.close()
    w = entry.target(None, 0)
    try:
        assert w.metrics()["objects"] >= 2
    finally:
        w.close()


def test_unknown_sort_by_and_bricks_are_errors():
    with pytest.raises(ValueError, match="sort_by"):
        TabletopWorld(SCENE, sort_by="shape")
    with pytest.raises(ValueError, match="colour"):
        TabletopWorld([BrickSpec("2x2", "purple", 0.5, 0.0, H / 2)])


@pytest.mark.parametrize("pos", [(0.55, 0.60, 0.05), (0.84, 0.38, H / 2)],
                         ids=["beside the table: falls", "on the table, out of reach"])
def test_a_scene_that_starts_with_a_lost_brick_is_refused(pos):
    # the Python API skips the scene file's checks: the world itself refuses, or the
    # episode would start lost and could end in a false "table clear"
    bricks = [BrickSpec("2x2", "red", 0.50, 0.0, H / 2), BrickSpec("2x4", "blue", *pos)]
    with pytest.raises(ValueError, match=r"starts with 1 lost object.*brick 1 \(blue 2x4\)"):
        TabletopWorld(bricks, sort_by="color")
