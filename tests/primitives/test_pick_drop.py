"""panda.pick_drop: pure planning on hand-made beliefs, and picks in the pybullet world."""

from __future__ import annotations

import numpy as np
import pytest
from truth_belief import run, truth_belief

from bt_clutter import registry
from bt_clutter.beliefs.table import TableBelief
from bt_clutter.domain.duplo import BRICK_SIZES, BrickSpec
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.domain.tabletop import TABLE_TOP_Z
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives.pick_drop import PickDrop, PickDropParams
from bt_clutter.sim.tabletop import TabletopWorld

pytestmark = pytest.mark.sim

H = BRICK_SIZES["2x2"][2]
SCENE = [
    BrickSpec("2x4", "red", 0.45, 0.12, H / 2, 0.4),  # isolated
    BrickSpec("2x2", "green", 0.55, -0.05, H / 2, 0.0),  # two touching bricks
    BrickSpec("2x2", "yellow", 0.55 + 0.0328, -0.05, H / 2, 0.0),
]


def test_registered_with_params():
    entry = registry.default_registry().get("primitive", "panda.pick_drop")
    assert entry is not None and entry.target is PickDrop
    assert "sort_by" in entry.params and "approach_height" in entry.params


def test_plan_picks_the_most_isolated_brick_with_a_grasp_across_it():
    belief = truth_belief(SCENE)
    plan = PickDrop().plan(belief, None, PickDropParams())
    assert plan.brick == 0
    assert plan.yaw == pytest.approx(0.4)
    grasp = plan.grasp
    assert np.allclose(grasp[:2], [0.45, 0.12], atol=0.002)
    # fingertips a few millimetres above the brick's bottom (the table)
    assert grasp[2] - PANDA_HAND.fingertip_below_target == pytest.approx(TABLE_TOP_Z + 0.004, abs=0.001)
    assert plan.approach[2] > grasp[2] + 0.05


def test_plan_targets_bricks_ids_and_regions():
    belief = truth_belief(SCENE)
    pd = PickDrop()
    assert pd.plan(belief, belief.bricks[2], PickDropParams()).brick == 2
    assert pd.plan(belief, 1, PickDropParams()).brick == 1
    region = belief.region(belief.bricks[1].region)
    assert pd.plan(belief, region, PickDropParams()).brick in (1, 2)


def test_no_brick_is_no_target():
    pd = PickDrop()
    with pytest.raises(PrimitiveFailure) as err:
        pd.plan(TableBelief(stamp=0.0, table_z=0.0), None, PickDropParams())
    assert err.value.reason == FailureReason.NO_TARGET
    with pytest.raises(PrimitiveFailure) as err:
        pd.plan(truth_belief(SCENE), 17, PickDropParams())
    assert err.value.reason == FailureReason.NO_TARGET
    with pytest.raises(PrimitiveFailure):
        pd.plan(None, None, PickDropParams())


@pytest.fixture()
def world():
    w = TabletopWorld(SCENE, sort_by="color")
    yield w
    w.close()


def test_pick_drop_sorts_an_isolated_brick_into_its_bin(world):
    pd = PickDrop()
    belief = truth_belief(world.truth_bricks())
    outcome = run(pd, world.robot, pd.plan(belief, None, PickDropParams()))
    assert outcome["label"] == "red" and outcome["brick"] == 0
    assert outcome["grasp_width"] == pytest.approx(BRICK_SIZES["2x4"][1], abs=0.004)
    world.step(0.5)
    m = world.metrics()
    assert m["sorted_correctly"] == 1 and m["pickup_attempts"] == 1
    assert m["empty_grasps"] == 0 and m["double_grasps"] == 0
    assert world.truth_where()[0] == "bin:red"
    assert world.robot.at_home()  # back out of the camera's view


def test_sorting_by_size_uses_the_size_bins():
    w = TabletopWorld(SCENE[:1], sort_by="size")
    try:
        pd = PickDrop()
        outcome = run(pd, w.robot, pd.plan(truth_belief(w.truth_bricks()), None, PickDropParams()))
        assert outcome["label"] == "2x4"
        w.step(0.5)
        assert w.truth_where()[0] == "bin:2x4"
    finally:
        w.close()


def test_grasping_where_there_is_no_brick_is_an_empty_grasp(world):
    pd = PickDrop()
    ghost = truth_belief([BrickSpec("2x2", "blue", 0.62, 0.15, H / 2, 0.0)])
    with pytest.raises(PrimitiveFailure) as err:
        run(pd, world.robot, pd.plan(ghost, None, PickDropParams()))
    assert err.value.reason == FailureReason.EMPTY_GRASP
    m = world.metrics()
    assert m["pickup_attempts"] == 1 and m["empty_grasps"] == 1
    assert world.robot.at_home()


def test_two_bricks_in_the_hand_are_a_double_grasp_still_dropped(world):
    # Believe the two touching bricks are one brick across both (as a merged cluster looks).
    pd = PickDrop()
    merged = BrickSpec("2x2", "green", 0.55 + 0.0164, -0.05, H / 2, np.pi / 2)
    plan = pd.plan(truth_belief([merged]), None, PickDropParams())
    with pytest.raises(PrimitiveFailure) as err:
        run(pd, world.robot, plan)
    assert err.value.reason == FailureReason.DOUBLE_GRASP
    world.step(0.5)
    m = world.metrics()
    assert m["double_grasps"] == 1
    assert world.truth_where()[1:] == ["bin:green", "bin:green"]


def test_unreachable_brick_fails_without_moving(world):
    pd = PickDrop()
    far = truth_belief([BrickSpec("2x2", "red", 0.84, 0.38, H / 2, 0.0)])
    q0 = world.robot.joint_positions()
    with pytest.raises(PrimitiveFailure) as err:
        run(pd, world.robot, pd.plan(far, None, PickDropParams()))
    assert err.value.reason == FailureReason.UNREACHABLE
    assert np.allclose(world.robot.joint_positions(), q0)
