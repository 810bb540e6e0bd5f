"""The pybullet shelf world, its scene generator, and the Panda's front grasp."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bt_clutter.domain.shelf import SHELF, TRAY
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.sim.panda_kinematics import hand_quaternion
from bt_clutter.sim.shelf import EDGE_PITCH, FRONT_PITCH, ShelfWorld
from bt_clutter.sim.shelf_scenes import (
    KINDS,
    LARGE_KINDS,
    cell_of,
    generate_shelf_scene,
    make_object,
    make_target,
    validate_objects,
    visible_points,
)

pytestmark = pytest.mark.sim


def run(motion) -> int:
    n = 0
    for _ in motion:
        n += 1
    return n


@pytest.fixture(scope="module")
def world():
    w = ShelfWorld([make_object("can", "green", 0.55, 0.0), make_target(0.62, 0.18)])
    yield w
    w.close()


@pytest.mark.parametrize(("n", "depth"), [(3, 1), (5, 1), (6, 2), (8, 2)])
def test_generated_scenes_are_valid_and_hide_the_target(n, depth):
    for seed in range(6):
        scene = generate_shelf_scene(n_objects=n, target_depth=depth, seed=seed)
        assert len(scene.objects) == n + 1
        assert validate_objects(scene.objects) == []
        t = scene.target_index
        assert visible_points(scene.objects, t, (0.0, 0.0, SHELF.support_z + 0.19)) == 0
        row, col = cell_of(scene.objects[t])
        assert row == depth  # behind `depth` objects in its column
        assert sum(1 for o in scene.objects if o.kind in LARGE_KINDS) == 1


def test_generator_is_seeded_and_refuses_impossible_requests():
    a = generate_shelf_scene(n_objects=5, target_depth=1, seed=4).objects
    b = generate_shelf_scene(n_objects=5, target_depth=1, seed=4).objects
    assert a == b
    with pytest.raises(ValueError, match="target_depth"):
        generate_shelf_scene(n_objects=1, target_depth=2)
    with pytest.raises(ValueError, match="do not fit"):
        generate_shelf_scene(n_objects=20, target_depth=1)


def test_generated_targets_are_hidden_in_the_rendered_image():
    for seed in (0, 1):
        with ShelfWorld(generate_shelf_scene(n_objects=4, target_depth=1, seed=seed)) as w:
            assert w.target_visible_pixels() == 0
            assert not w.metrics()["target_found"]


def test_world_metrics_and_static_geometry(world):
    m = world.metrics()
    assert m["objects"] == 2 and m["target_found"]  # the target stands in plain view here
    assert m["dropped_objects"] == m["lost_objects"] == m["knocked_over"] == 0
    assert m["shelf_collisions"] == 0
    assert world.truth_where() == ["shelf", "shelf"]
    frame = world.observe()
    assert frame.rgb.shape == (240, 320, 3)
    # The camera sits 19 cm above the support, looking into the shelf.
    eye = np.linalg.inv(frame.view)[:3, 3]
    assert eye[2] == pytest.approx(SHELF.support_z + 0.19)


def test_the_world_names_its_scene_for_the_run_summary(world):
    from bt_clutter.sim.shelf_scene_file import load_shelf_scene

    assert world.scene_name == "objects"  # a list of specs
    with ShelfWorld(generate_shelf_scene(n_objects=3, target_depth=1, seed=4)) as generated:
        assert generated.scene_name == "shelf-3-d1-s4"
    path = Path(__file__).resolve().parents[2] / "trees" / "shelves" / "fig-3-10.yaml"
    with ShelfWorld(load_shelf_scene(path)) as from_file:
        assert from_file.scene_name == "fig-3-10"


def test_objects_knocked_over_and_dropped_are_counted():
    with ShelfWorld([make_object("bottle", "blue", 0.56, 0.0), make_target(0.66, 0.1)]) as w:
        import pybullet as p

        body = w.truth_body_ids()[0]
        p.resetBasePositionAndOrientation(body, [0.56, 0.0, SHELF.support_z + 0.031],
                                          p.getQuaternionFromEuler([math.pi / 2, 0, 0]),
                                          physicsClientId=w.client)
        w.step(0.5)
        assert w.metrics()["knocked_over"] == 1
        p.resetBasePositionAndOrientation(body, [0.2, 0.6, 0.2], [0, 0, 0, 1],
                                          physicsClientId=w.client)
        w.step(0.5)
        assert w.metrics()["dropped_objects"] == 1


@pytest.mark.parametrize(("pos", "yaw", "approach"), [
    ((0.48, 0.0, 0.69), 0.0, "front"), ((0.55, -0.2, 0.70), 0.0, "front"),
    ((0.55, 0.2, 0.735), math.pi / 2, "front"),
    ((TRAY.slot_xy(0)[0], TRAY.center_y, 0.68), 0.0, "front"),
    ((0.66, 0.1, 0.68), 0.0, "front_pitched"), ((0.72, -0.05, 0.71), 0.0, "front_pitched"),
    ((0.66, -0.1, 0.725), math.pi / 2, "front_pitched")])
def test_front_grasp_ik_reaches_shelf_poses(world, pos, yaw, approach):
    import pybullet as p

    robot = world.robot
    q = robot.solve_ik(pos, yaw, approach=approach)
    assert q is not None
    got, quat = robot._shadow_fk(q)
    assert np.linalg.norm(got - np.array(pos)) < 0.002
    # Gripper axis along +X, level or pitched down (less when edge-on), turned `yaw` about
    # it (either symmetric hand).
    pitch = robot.pitch_at(yaw, approach)
    want_pitch = 0.0 if approach == "front" else FRONT_PITCH if yaw == 0.0 else EDGE_PITCH
    assert pitch == pytest.approx(want_pitch, abs=1e-9)
    m = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    assert m[:, 2] == pytest.approx([math.cos(pitch), 0.0, -math.sin(pitch)], abs=0.03)
    want = np.array(p.getMatrixFromQuaternion(hand_quaternion(yaw, approach, pitch))).reshape(3, 3)
    assert abs(abs(float(m[:, 1] @ want[:, 1])) - 1.0) < 0.03
    turn = robot._yaw_of(quat, approach)
    assert min(abs(turn - yaw), abs(abs(turn - yaw) - math.pi)) < 0.03
    assert not robot.collides(q)  # clear of the shelf's boards


# Too far, beside the shelf, too near the base, the hand's housing in the side wall, the
# housing of the edge-on hand on the support.
@pytest.mark.parametrize(("pos", "yaw"), [((0.95, 0.0, 0.69), 0.0), ((0.60, 0.55, 0.69), 0.0),
                                          ((0.10, 0.0, 0.69), 0.0), ((0.55, -0.27, 0.69), 0.0),
                                          ((0.55, 0.0, 0.69), math.pi / 2)])
def test_front_grasp_ik_refuses_unreachable_poses_with_the_arm_still(world, pos, yaw):
    robot = world.robot
    assert robot.solve_ik(pos, yaw, approach="front") is None
    assert not robot.can_reach(pos, yaw, approach="front")
    before = robot.joint_positions()
    with pytest.raises(PrimitiveFailure) as failure:
        next(iter(robot.move_to(pos, yaw, approach="front")))
    assert failure.value.reason == FailureReason.UNREACHABLE
    assert np.allclose(robot.joint_positions(), before)


def test_front_motion_follows_a_straight_line_into_the_shelf(world):
    robot = world.robot
    # Beside the can, its housing clear of it (the hand is 21 cm wide across Y).
    run(robot.transit_to((0.37, -0.18, 0.69), approach="front"))
    robot.check_lines((0.37, -0.18, 0.69), [([(0.55, -0.18, 0.69)], 0.0)], approach="front")
    run(robot.move_to((0.55, -0.18, 0.69), speed=0.1, approach="front"))
    pos, yaw = robot.ee_pose("front")
    assert np.linalg.norm(pos - [0.55, -0.18, 0.69]) < 0.005
    assert abs(yaw) < 0.05
    run(robot.move_to((0.37, -0.18, 0.69), speed=0.2, approach="front"))
    run(robot.go_home())
    assert robot.at_home()
    assert world.metrics()["shelf_collisions"] == 0


def test_kinds_are_known():
    assert {"salt_shaker", "cereal_box", "pot"} <= set(KINDS)
    assert KINDS["salt_shaker"].size == (0.04, 0.04, 0.10)


def test_a_level_hand_cannot_reach_the_second_row_through_the_support_edge():
    """Why the pitched hand: level, the Panda's wrist hangs below the gripper axis and the
    forearm meets the support's front edge reaching for the second row (a grasp target at
    0.66 m); the robot's kinematic copy among the shelf's boards says so. Without the
    boards, the level IK alone would let the arm try (and hit the edge)."""
    from bt_clutter.sim.panda import PandaRobot

    with ShelfWorld([make_target(0.735, 0.2)], settle_time=0.0) as world:
        robot = world.robot
        assert robot.solve_ik((0.50, 0.0, 0.69), approach="front") is not None
        assert robot.solve_ik((0.66, 0.0, 0.69), approach="front") is None
        assert robot.solve_ik((0.66, 0.0, 0.69), approach="front_pitched") is not None
        blind = PandaRobot(world.client, base_position=(0.0, 0.0, 0.0))  # knows no shelf
        try:
            q = blind.solve_ik((0.66, 0.0, 0.69), approach="front")
            assert q is not None and robot.collides(q)
        finally:
            blind.close()


def test_the_pitched_hand_reaches_into_the_second_row_without_touching_the_shelf(world):
    robot = world.robot  # beside the can, its housing clear of it
    pitched = "front_pitched"
    run(robot.transit_to((0.37, -0.15, 0.69), approach=pitched))
    robot.check_lines((0.37, -0.15, 0.69), [([(0.70, -0.15, 0.69)], 0.0)], approach=pitched)
    run(robot.move_to((0.70, -0.15, 0.69), speed=0.15, approach=pitched))
    pos, yaw = robot.ee_pose(pitched)
    assert np.linalg.norm(pos - [0.70, -0.15, 0.69]) < 0.005 and abs(yaw) < 0.05
    run(robot.move_to((0.37, -0.15, 0.69), speed=0.2, approach=pitched))
    run(robot.go_home())
    assert world.metrics()["shelf_collisions"] == 0


def test_front_reach_is_the_robots_ik_among_the_boards(world):
    reach = world.front_reach()
    assert reach is world.front_reach()  # computed once per layout
    inner, middle, outer = (np.abs(reach.ys) <= 0.15, np.abs(reach.ys) <= 0.2,
                            np.abs(reach.ys) >= 0.27)
    # Level: the first row (grasps up to ~0.56 m) but not the second (~0.64 m).
    assert np.all((reach.grasp_x[inner] >= 0.55) & (reach.grasp_x[inner] < 0.62))
    # Pitched: the second row's grasps and pushes, and beyond.
    assert np.all(reach.pitched_grasp_x[inner] >= 0.72)
    assert np.all(reach.pitched_push_x[middle] >= 0.64)
    assert np.all(reach.pitched_grasp_x[outer] < 0.50)  # the housing meets a side wall
    robot = world.robot
    for y, x in ((0.02, 0.70), (-0.13, 0.70), (0.12, 0.65)):
        assert reach.reachable("grasp", x, y, "front_pitched")[0]
        assert not reach.reachable("grasp", x, y, "front")[0]
        robot.check_lines((0.37, y, 0.67), [([(x, y, 0.67)], 0.0)], approach="front_pitched")
    assert not reach.reachable("grasp", 0.60, 0.30, "front_pitched")[0]
    assert robot.solve_ik((0.60, 0.30, 0.67), approach="front_pitched") is None
    # An outer column's second row: only the angled hand of its side, along its line.
    for y, hand in ((0.275, "front_angled_left"), (-0.275, "front_angled_right")):
        assert not reach.reachable("grasp", 0.73, y, "front_pitched")[0]
        assert reach.reachable("grasp", 0.73, y, hand)[0]
        heading = math.radians(33.0) * np.sign(y)
        start = (0.37, y - math.tan(heading) * 0.36, 0.67)
        robot.check_lines(start, [([(0.73, y, 0.67)], 0.0)], approach=hand)


def test_the_reach_table_is_kept_on_disk_unchanged(tmp_path, monkeypatch):
    from bt_clutter.geometry.shelf import FrontReach
    from bt_clutter.sim.shelf_reach import load_front_reach, reach_cache_file, save_front_reach

    monkeypatch.setenv("BT_CLUTTER_CACHE", str(tmp_path))
    path = reach_cache_file()
    assert path is not None and path.parent == tmp_path
    assert load_front_reach(path) is None
    ys = np.array([-0.1, 0.0, 0.1])
    reach = FrontReach(ys, np.array([0.5, np.nan, 0.6]), ys + 0.6, ys + 0.7, ys + 0.8)
    save_front_reach(path, reach)
    back = load_front_reach(path)
    assert back is not None
    for a, b in zip((back.ys, back.grasp_x, back.pitched_push_x),
                    (reach.ys, reach.grasp_x, reach.pitched_push_x), strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    monkeypatch.setenv("BT_CLUTTER_CACHE", "")
    assert reach_cache_file() is None


def test_shelf_contacts_count_touches_not_passes_within_bullets_margin():
    """Episode (6, 2, 12) of the shelf experiment: a push's stroke held the elbow (link 4)
    4.0 mm above the support's front edge, clear by the planner's margin, and Bullet
    reported a contact point there (4 mm apart, no force). That is not a touch; the same
    elbow pressed into the edge is."""
    import pybullet as p

    passing = np.array([0.7932, -0.4866, -0.9436, -2.0627, -0.4961, 3.3189, 2.456])
    with ShelfWorld([make_target(0.735, 0.2)], settle_time=0.0) as world:
        robot = world.robot
        robot._reset_arm(passing, 0.0)
        robot._hold(passing)
        run(robot.wait(0.3))
        near = [c for b in world.shelf_bodies
                for c in p.getContactPoints(robot.body, b, physicsClientId=world.client)]
        assert near and min(c[8] for c in near) > 0.003  # Bullet's margin point, 4 mm apart
        assert not robot.collides(robot.joint_positions())
        assert world.metrics()["shelf_collisions"] == 0
        pressed = passing + np.array([0.0, 0.03, 0, 0, 0, 0, 0])  # the shoulder lowers the elbow
        robot._reset_arm(pressed, 0.0)
        robot._hold(pressed)
        run(robot.wait(0.3))
        m = world.metrics()
        assert m["shelf_collisions"] == 1 and m["shelf_contact_ticks"] > 0


def test_a_scene_that_starts_with_a_dropped_object_is_refused():
    # in front of the support board: it falls while the scene settles
    fallen = make_object("can", "green", SHELF.front_x - 0.15, 0.0)
    with pytest.raises(ValueError, match=r"starts with 1 lost object.*object 0 \(can\) dropped"):
        ShelfWorld([fallen, make_target(0.62, 0.18)])
