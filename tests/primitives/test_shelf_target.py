"""The search target as a perceived object: referenced by `{object: target}`, removed to the
tray, its own box never counted against its grasp, and a box in its way still refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bt_clutter.beliefs.shelf import TARGET_ID, ObjectBox
from bt_clutter.domain.shelf import TARGET
from bt_clutter.perception.shelf import perceive as shelf_perceive
from bt_clutter.perception.shelf import shelf_params
from bt_clutter.planners.shelf import SearchParams
from bt_clutter.planners.shelf.clearance import plan_clearance
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives._pick_place import PickPlaceParams
from bt_clutter.primitives.remove import Remove
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import make_object, make_target

pytestmark = pytest.mark.sim

# The target in the open, a can beside it.
SCENE = [make_object("can", "yellow", 0.545, -0.17), make_target(0.60, 0.05, 0.0)]
TARGET_INDEX = 1


def run(execution) -> object:
    try:
        while True:
            next(execution)
    except StopIteration as done:
        return done.value


def perceive(observation, previous=None):
    return shelf_perceive(observation, previous, **shelf_params(seed=0))


def in_front_of(box: ObjectBox, ident: int) -> ObjectBox:
    """A box standing right in front of ``box`` (between it and the robot)."""
    d = np.array([box.hi[0] - box.lo[0] + 0.01, 0.0, 0.0])
    return ObjectBox(ident, box.lo - d, box.hi - d, box.lo - d, box.hi - d,
                     np.array([0.2, 0.2, 0.8]), 100)


def test_the_target_is_a_perceived_object_a_remove_takes_to_the_tray():
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
        assert belief.target is not None and belief.target.id == TARGET_ID
        assert belief.object(TARGET_ID) is belief.target
        assert all(not o.is_target for o in belief.objects)  # the planner's objects
        remove = Remove()
        plan = remove.plan(belief, {"object": "target"}, PickPlaceParams())
        assert plan.object == TARGET_ID
        record = run(remove.execute(world.robot, plan))
        assert world.truth_where()[TARGET_INDEX] == "tray"
        assert abs(record["grasp_width"] - TARGET.size[1]) < 0.015
        assert world.metrics()["target_on_tray"] is True
        assert perceive(world.observe(), belief).target is None


def test_a_box_in_front_of_the_target_is_refused_and_cleared_by_the_planner():
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
    assert belief.target is not None
    blocker = in_front_of(belief.target, 7)
    blocked = dataclasses.replace(belief, objects=[*belief.objects, blocker])
    with pytest.raises(PrimitiveFailure) as exc:
        Remove().plan(blocked, {"object": "target"}, PickPlaceParams())
    assert exc.value.reason == FailureReason.COLLISION
    assert exc.value.detail == "the hand reaching for the target would hit object 7"
    plan = plan_clearance(blocked, SearchParams.of(k_v=20), np.random.default_rng(0))
    assert not plan.exhausted and [m.object for m in plan.moves] == [7]
    assert plan.gain == 1.0
    assert plan_clearance(belief, SearchParams.of(k_v=20), np.random.default_rng(0)).moves == ()


def test_a_reference_to_an_unseen_target_is_no_target():
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
    unseen = dataclasses.replace(belief, target=None)
    with pytest.raises(PrimitiveFailure) as exc:
        Remove().plan(unseen, {"object": "target"}, PickPlaceParams())
    assert exc.value.reason == FailureReason.NO_TARGET and "not seen" in exc.value.detail
