"""The Panda: reaching, unreachable poses, IK checks without side effects, the gripper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bt_clutter.domain.duplo import BRICK_SIZES, BrickSpec
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.domain.tabletop import TABLE_TOP_Z
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.sim.panda_kinematics import CONTROL_DT, normalize_yaw
from bt_clutter.sim.tabletop import TabletopWorld

pytestmark = pytest.mark.sim

H = BRICK_SIZES["2x2"][2]


def run(motion):
    n = 0
    for _ in motion:
        n += 1
    return n


@pytest.fixture()
def world():
    w = TabletopWorld([BrickSpec("2x2", "red", 0.50, 0.05, H / 2, 0.3),
                       BrickSpec("2x4", "blue", 0.45, -0.10, H / 2, -0.6)])
    yield w
    w.close()


def test_move_to_reaches_the_pose_within_millimetres(world):
    robot = world.robot
    run(robot.transit_to((0.45, 0.15, 0.20), 0.5))
    t0 = world.clock.now
    ticks = run(robot.move_to((0.55, 0.15, 0.12), -0.4, speed=0.2))
    pos, yaw = robot.ee_pose()
    assert np.linalg.norm(pos - [0.55, 0.15, 0.12]) < 0.004
    assert abs(normalize_yaw(yaw - (-0.4))) < 0.02
    # one yield per control tick, time counted in simulated seconds
    assert world.clock.now - t0 == pytest.approx(ticks * CONTROL_DT, abs=1e-6)
    assert ticks >= 0.13 / 0.2 / CONTROL_DT


def test_straight_line_motion_stays_on_the_line(world):
    robot = world.robot
    run(robot.transit_to((0.40, -0.05, 0.10), 0.0))
    start, goal = np.array([0.40, -0.05, 0.10]), np.array([0.60, 0.05, 0.10])
    worst = 0.0
    for _ in robot.move_to(goal, 0.0, speed=0.15):
        pos, _ = robot.ee_pose()
        d = goal - start
        t = np.clip(np.dot(pos - start, d) / np.dot(d, d), 0, 1)
        worst = max(worst, float(np.linalg.norm(pos - (start + t * d))))
    assert worst < 0.01


def test_unreachable_pose_raises_before_moving(world):
    robot = world.robot
    q0 = robot.joint_positions()
    t0 = world.clock.now
    for target in [(1.10, 0.0, 0.05), (0.50, 0.0, -0.05), (0.05, 0.0, 0.3)]:
        with pytest.raises(PrimitiveFailure) as err:
            run(robot.move_to(target, 0.0))
        assert err.value.reason == FailureReason.UNREACHABLE
        assert not robot.can_reach(target, 0.0)
    assert world.clock.now == t0
    assert np.allclose(robot.joint_positions(), q0)


@pytest.mark.parametrize("x", [0.26, 0.28, 0.30])
def test_top_down_grasps_reach_the_table_near_the_base(world, x):
    # A brick pushed to the work area's near edge (x < 0.32) must still be pickable:
    # the folded IK family reaches every yaw there.
    robot = world.robot
    for y in (-0.1, 0.0, 0.1):
        for yaw in np.linspace(-math.pi / 2, math.pi / 2, 5):
            assert robot.can_reach((x, y, TABLE_TOP_Z + H / 2), float(yaw)), (x, y, yaw)


def test_can_reach_leaves_the_simulation_unchanged(world):
    robot = world.robot
    q0 = robot.joint_positions()
    bricks0 = world.truth_bricks()
    t0 = world.clock.now
    assert robot.can_reach((0.50, 0.05, 0.02), 0.3)
    assert robot.can_reach((0.65, -0.15, 0.05), 1.2)
    assert not robot.can_reach((0.95, 0.3, 0.02), 0.0)
    assert np.array_equal(robot.joint_positions(), q0)
    assert world.truth_bricks() == bricks0
    assert world.clock.now == t0


def test_gripper_closes_on_a_brick_to_its_width_and_holds_it(world):
    robot = world.robot
    x, y = 0.50, 0.05
    run(robot.open_gripper())
    assert robot.gripper_width() == pytest.approx(0.08, abs=0.002)
    run(robot.transit_to((x, y, 0.12), 0.3))
    run(robot.move_to((x, y, TABLE_TOP_Z + 0.004 + PANDA_HAND.fingertip_below_target), 0.3, speed=0.1))
    run(robot.close_gripper())
    assert robot.gripper_width() == pytest.approx(BRICK_SIZES["2x2"][1], abs=0.004)
    run(robot.move_to((x, y, 0.15), 0.3, speed=0.1))
    assert robot.gripper_width() == pytest.approx(BRICK_SIZES["2x2"][1], abs=0.004)
    lifted = world.truth_bricks()[0]
    assert lifted.z > 0.10
    m = world.metrics()
    assert m["pickup_attempts"] == 1 and m["empty_grasps"] == 0 and m["double_grasps"] == 0


def test_closing_on_nothing_is_an_empty_grasp(world):
    robot = world.robot
    run(robot.transit_to((0.60, 0.15, 0.10), 0.0))
    run(robot.move_to((0.60, 0.15, 0.015), 0.0, speed=0.1))
    run(robot.close_gripper())
    assert robot.gripper_width() < 0.005
    run(robot.move_to((0.60, 0.15, 0.10), 0.0, speed=0.1))
    m = world.metrics()
    assert m["pickup_attempts"] == 1 and m["empty_grasps"] == 1
    # pushing with closed fingers is not a pickup attempt
    run(robot.close_gripper(grasp=False))
    assert world.metrics()["pickup_attempts"] == 1


def test_go_home_and_halt(world):
    robot = world.robot
    run(robot.transit_to((0.5, 0.0, 0.15), 0.0))
    assert not robot.at_home()
    run(robot.go_home())
    assert robot.at_home()
    gen = robot.move_to((0.5, 0.1, 0.2), 0.0, speed=0.1)
    for _ in range(5):
        next(gen)
    gen.close()
    robot.halt()
    here = robot.ee_pose()[0]
    run(robot.wait(0.5))
    assert np.linalg.norm(robot.ee_pose()[0] - here) < 0.01
    assert math.isfinite(world.clock.now)
