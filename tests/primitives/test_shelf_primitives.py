"""The shelf primitives on the physics world: relocate, push, remove and replace."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.shelf import Move
from bt_clutter.domain.shelf import TRAY
from bt_clutter.perception.shelf import perceive as shelf_perceive
from bt_clutter.perception.shelf import shelf_params
from bt_clutter.planners.shelf import REPLACE, SearchParams, SearchProblem, TrayItem
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives._pick_place import PickPlaceParams
from bt_clutter.primitives.push import Push, PushParams
from bt_clutter.primitives.relocate import Relocate
from bt_clutter.primitives.remove import Remove, tray_contents
from bt_clutter.primitives.replace import Replace
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import make_object, make_target

pytestmark = pytest.mark.sim


def perceive(observation, previous=None):
    """The shelf pipeline with its parameters filled and the RANSAC seed of these tests."""
    return shelf_perceive(observation, previous, **shelf_params(seed=0))


SCENE = [make_object("cereal_box", "blue", 0.545, 0.02), make_object("can", "yellow", 0.545, -0.17),
         make_object("bottle", "green", 0.55, 0.21), make_target(0.66, 0.03, 0.3)]
CEREAL, CAN, BOTTLE = 0, 1, 2


def run(execution) -> object:
    try:
        while True:
            next(execution)
    except StopIteration as done:
        return done.value


def nearest(belief, spec):
    return min(belief.objects, key=lambda o: np.linalg.norm(o.center[:2] - [spec.x, spec.y]))


def planned_move(belief, obj, kind: str) -> Move:
    problem = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=10), seed=0)
    i = next(k for k, o in enumerate(problem.objects) if o.id == obj.id)
    ds = problem.dest.of_object[i]
    assert len(ds) and problem.dest.kind[int(ds[0])] == kind
    return problem.move(int(ds[0]))


def test_relocate_moves_the_object_to_its_destination():
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
        can = nearest(belief, SCENE[CAN])
        move = planned_move(belief, can, "pick")
        outcome = run(Relocate().execute(world.robot, Relocate().plan(belief, move.as_dict(), PickPlaceParams())))
        truth = world.truth_objects()
        dest = (np.array(move.dest_lo[:2]) + move.dest_hi[:2]) / 2
        assert np.linalg.norm([truth[CAN].x - dest[0], truth[CAN].y - dest[1]]) < 0.03
        assert outcome["kind"] == "pick" and outcome["grasp_width"] > 0.05
        for i in (CEREAL, BOTTLE):  # nothing else was disturbed
            assert np.hypot(truth[i].x - SCENE[i].x, truth[i].y - SCENE[i].y) < 0.01
        m = world.metrics()
        assert m["shelf_collisions"] == 0 and m["knocked_over"] == 0 and m["dropped_objects"] == 0
        assert world.robot.at_home()


def test_relocate_refuses_what_it_cannot_do_before_moving():
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
        cereal, can = nearest(belief, SCENE[CEREAL]), nearest(belief, SCENE[CAN])
        with pytest.raises(PrimitiveFailure) as wide:
            Relocate().plan(belief, Move(cereal.id, "pick", tuple(cereal.lo), tuple(cereal.hi),
                                         tuple(cereal.lo), tuple(cereal.hi)), PickPlaceParams())
        assert wide.value.reason == FailureReason.BLOCKED
        # Onto the bottle: the destination is not free.
        bottle = nearest(belief, SCENE[BOTTLE])
        with pytest.raises(PrimitiveFailure) as onto:
            Relocate().plan(belief, Move(can.id, "pick", tuple(can.lo), tuple(can.hi),
                                         tuple(bottle.lo), tuple(bottle.hi)), PickPlaceParams())
        assert onto.value.reason == FailureReason.COLLISION
        # Wider than the grasp limit the tree sets (perceived width, across the fingers).
        with pytest.raises(PrimitiveFailure) as narrow:
            Relocate().plan(belief, Move(can.id, "pick", tuple(can.lo), tuple(can.hi),
                                         tuple(can.lo), tuple(can.hi)), PickPlaceParams(max_width=0.05))
        assert narrow.value.reason == FailureReason.BLOCKED and "at most 50" in str(narrow.value)
        # Beyond the hand's reach (checked for IK before the arm moves).
        deep = can.moved_to(0.95, -0.17)
        plan = Relocate().plan(belief, Move(can.id, "pick", tuple(can.lo), tuple(can.hi),
                                            tuple(deep.lo), tuple(deep.hi)), PickPlaceParams(check_collisions=False))
        before = world.robot.joint_positions()
        with pytest.raises(PrimitiveFailure) as far:
            next(Relocate().execute(world.robot, plan))
        assert far.value.reason == FailureReason.UNREACHABLE
        assert np.allclose(world.robot.joint_positions(), before)


def test_push_slides_a_wide_object_sideways_and_reveals_the_target():
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
        cereal = nearest(belief, SCENE[CEREAL])
        shifted = cereal.moved_to(cereal.center[0], cereal.center[1] - 0.08)
        move = Move(cereal.id, "push", tuple(cereal.lo), tuple(cereal.hi), tuple(shifted.lo),
                    tuple(shifted.hi))
        outcome = run(Push().execute(world.robot, Push().plan(belief, move.as_dict(), PushParams())))
        truth = world.truth_objects()
        assert outcome["kind"] == "push"
        assert truth[CEREAL].y < SCENE[CEREAL].y - 0.05  # slid towards -Y
        assert world.metrics()["target_found"] and world.metrics()["knocked_over"] == 0
        after = perceive(world.observe(), belief)
        assert after.target is not None  # and perception sees it


def test_a_failed_pick_falls_back_to_a_push_towards_the_destination():
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
        cereal = nearest(belief, SCENE[CEREAL])
        far = cereal.moved_to(0.47, 0.10)
        plan = Push().plan(belief, Move(cereal.id, "pick", tuple(cereal.lo), tuple(cereal.hi),
                                        tuple(far.lo), tuple(far.hi)).as_dict(), PushParams())
        assert plan.pose.dy > 0.03  # towards the pick's destination (+Y), where free


def test_remove_to_the_tray_and_replace():
    """Two removes fill the tray, the farthest slot first (the hand comes in along +X, and
    is carried across in front of the tray): the first object stays on it, upright."""
    with ShelfWorld(SCENE) as world:
        belief = perceive(world.observe())
        can = nearest(belief, SCENE[CAN])
        remove = Remove()
        record = run(remove.execute(world.robot, remove.plan(belief, can.id, PickPlaceParams())))
        assert record["tray_slot"] == TRAY.slots - 1
        assert world.truth_where()[CAN] == "tray"
        belief = perceive(world.observe(), belief)
        second = run(remove.execute(world.robot, remove.plan(belief, nearest(belief, SCENE[BOTTLE]).id, PickPlaceParams())))
        assert second["tray_slot"] == 0
        assert world.truth_where()[CAN] == "tray" and world.truth_where()[BOTTLE] == "tray"
        m = world.metrics()
        assert m["on_tray"] == 2 and m["dropped_objects"] == 0 and m["knocked_over"] == 0
        belief = perceive(world.observe(), belief)
        back = run(Replace().execute(world.robot, Replace().plan(belief, second, PickPlaceParams())))
        assert world.truth_where()[BOTTLE] == "shelf" and world.truth_where()[CAN] == "tray"
        truth = world.truth_objects()[BOTTLE]
        assert np.hypot(truth.x - back["destination"][0], truth.y - back["destination"][1]) < 0.03
        assert world.metrics()["dropped_objects"] == 0
        # The planner's replace (the tray full again: its record) puts the can where planned.
        belief = perceive(world.observe(), belief)
        items = (TrayItem(record["tray_slot"], tuple(record["size"])),)
        problem = SearchProblem.build(belief, SearchParams.of(k_t=500, k_v=10, tray_slots=0,
                                                           tray_items=items), seed=0)
        move = next(problem.move(int(d)) for d in range(len(problem.dest.obj))
                    if problem.dest.kind[d] == REPLACE)
        assert move.object == record["tray_slot"]
        done = run(Replace().execute(world.robot, Replace().plan(belief, move.as_dict(), PickPlaceParams())))
        assert done["kind"] == REPLACE and world.truth_where()[CAN] == "shelf"
        truth = world.truth_objects()[CAN]
        centre = (np.array(move.dest_lo[:2]) + move.dest_hi[:2]) / 2
        assert np.hypot(truth.x - centre[0], truth.y - centre[1]) < 0.03
        assert world.metrics()["dropped_objects"] == 0 and world.metrics()["knocked_over"] == 0


def test_the_planned_remove_to_the_near_tray_slot_runs_with_the_planned_pitched_hand():
    """The reach table says the level hand cannot serve tray slot 0; with slot 1 taken, the
    planner's remove goes there with the pitched hand, and the primitive makes that move."""
    with ShelfWorld(SCENE) as world:
        reach = world.front_reach()
        assert not reach.reaches_tray(0, 0.05, "front") and reach.reaches_tray(0, 0.05, "front_pitched")
        assert reach.reaches_tray(1, 0.05, "front")
        belief = perceive(world.observe())
        can = nearest(belief, SCENE[CAN])
        taken = {"object": 99, "tray_slot": 1, "size": [0.05, 0.05, 0.1], "from": [0.5, 0.0]}
        tray_contents(world.robot)[1] = taken  # the robot's record: slot 1 holds something
        params = SearchParams.of(k_t=500, k_v=10, reach=reach, tray_slots=1,
                                 tray_items=(TrayItem(1, (0.05, 0.05, 0.1)),))
        problem = SearchProblem.build(belief, params, seed=0)
        i = next(k for k, o in enumerate(problem.objects) if o.id == can.id)
        move = next(problem.move(int(d)) for d in problem.dest.of_object[i]
                    if problem.dest.kind[d] == "remove")
        assert (move.tray_slot, move.approach) == (0, "front_pitched")
        plan = Remove().plan(belief, move.as_dict(), PickPlaceParams())
        assert (plan.slot, plan.approach) == (0, "front_pitched")
        record = run(Remove().execute(world.robot, plan))
        assert record["tray_slot"] == 0 and world.truth_where()[CAN] == "tray"
        assert world.metrics()["knocked_over"] == 0 and world.metrics()["dropped_objects"] == 0


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_the_angled_hand_takes_a_target_from_an_outer_columns_second_row(side):
    """At (0.73, +-0.275) the straight hands' housing meets the side wall; the remove takes
    the perceived target with the angled hand of its side (in and out along its heading,
    the pitched hand's tray leg) onto the tray, the shelf untouched."""
    with ShelfWorld([make_target(0.73, side * 0.275)]) as world:
        belief = perceive(world.observe())
        plan = Remove().plan(belief, {"object": "target"}, PickPlaceParams())
        assert plan.approach == ("front_angled_left" if side > 0 else "front_angled_right")
        assert all(plan.conflicts[a] for a in ("front", "front_pitched"))  # the wall
        record = run(Remove().execute(world.robot, plan))
        m = world.metrics()
        assert record["object"] == -1 and m["target_on_tray"]
        assert m["shelf_collisions"] == 0 and m["shelf_contact_ticks"] == 0
        assert m["knocked_over"] == 0 and m["dropped_objects"] == 0
