"""The ``plan_shelf_search`` node, ticked directly on a hand-built belief."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from bt_clutter.beliefs.shelf import Move, ObjectBox, ShelfBelief, VoxelBelief, VoxelGrid
from bt_clutter.context import RunState
from bt_clutter.domain.shelf import SHELF, TRAY
from bt_clutter.loader import load_tree
from bt_clutter.seeds import BEFORE_STREAMS, Streams

EYE = np.array([0.0, 0.0, SHELF.support_z + 0.19])


def _push_only_belief() -> ShelfBelief:
    """A cereal box (12 cm wide: push-only) in the middle of the front row; the front strip
    of the shelf seen free, and behind the box's -Y half: the target can hide only behind
    its +Y half, which a push of 12-15 cm towards -Y reveals whole."""
    lo = np.array([0.52, -0.06, SHELF.support_z])
    hi = np.array([0.58, 0.06, SHELF.support_z + 0.22])
    box = ObjectBox(0, lo, hi, lo, hi, np.array([0.5, 0.2, 0.6]), 100)
    glo = np.array([SHELF.front_x, -0.3, SHELF.support_z])
    ghi = np.array([SHELF.back_x, 0.3, SHELF.support_z + 0.12])
    grid = VoxelGrid.from_bounds(glo, ghi, 0.01)
    occupied = grid.in_boxes(lo[None], hi[None])
    c = grid.centers()
    free = ((c[:, 0] < 0.60) | (c[:, 1] < 0.0)) & ~occupied
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -SHELF.support_z]), SHELF.support_z, glo, ghi,
                       EYE, [box], None, VoxelBelief(grid, free, occupied))


def _plan(loaded, belief: ShelfBelief, move=None, failure=None) -> Move:
    bb = py_trees.blackboard.Blackboard
    bb.set("/belief", belief)
    if move is not None:
        bb.set("/move", move)
        bb.set("/last_failure", failure)
    loaded.root.tick_once()
    assert loaded.root.status == Status.SUCCESS, loaded.root.feedback_message
    plan = bb.get("/plan")
    assert plan
    return Move.from_dict(plan[0])


def _centre(m: Move) -> np.ndarray:
    return (np.asarray(m.dest_lo[:2]) + np.asarray(m.dest_hi[:2])) / 2.0


@pytest.mark.parametrize("failure", ["slipped", "unreachable"])
def test_a_move_that_failed_with_its_object_still_there_is_not_planned_again(write_tree, failure):
    """The box did not move (the same push would slide it the same way): the next plan
    pushes it elsewhere; without the memory the planner repeats the push."""
    text = """
        tree: t
        inputs: [belief]
        blackboard: {horizon: 1}
        root: {plan_shelf_search: {k_t: 400, k_v: 50, remember_refusals: %s}}
    """
    belief = _push_only_belief()
    remembering = load_tree(write_tree(text % "true"))
    remembering.seed_blackboard()
    first = _plan(remembering, belief)
    assert first.kind == "push"
    again = _plan(remembering, belief, first.as_dict(), failure)
    assert np.linalg.norm(_centre(again) - _centre(first)) > 0.05
    # Without the memory, whether the planner repeats the push depends on its target-pose
    # samples (k_t = 400: the two sides of the box score alike): over a few seeds it does.
    repeats = 0
    for seed in range(6):
        py_trees.blackboard.Blackboard.clear()
        forgetting = load_tree(write_tree(text % "false", name=f"forget{seed}.yaml"),
                               run=RunState(streams=Streams(seed, BEFORE_STREAMS)))
        forgetting.seed_blackboard()
        first = _plan(forgetting, belief)
        repeated = _plan(forgetting, belief, first.as_dict(), failure)
        repeats += int(np.linalg.norm(_centre(repeated) - _centre(first)) <= 0.05)
    assert repeats > 0


def _deep_box_belief() -> ShelfBelief:
    """A 10 cm deep tea box hiding a can, only the 9 cm strip in front seen free: no place
    on the shelf fits the tea box, a remove to the tray reveals the can's side."""
    boxes = [([0.52, -0.03], [0.62, 0.03], 0.14), ([0.65, -0.02], [0.714, 0.044], 0.13)]
    objects = []
    for i, (lo2, hi2, h) in enumerate(boxes):
        lo, hi = np.array([*lo2, SHELF.support_z]), np.array([*hi2, SHELF.support_z + h])
        objects.append(ObjectBox(i, lo, hi, lo, hi, np.array([0.2, 0.2, 0.8]), 100))
    glo = np.array([SHELF.front_x, -0.3, SHELF.support_z])
    ghi = np.array([SHELF.back_x, 0.3, SHELF.support_z + 0.12])
    grid = VoxelGrid.from_bounds(glo, ghi, 0.01)
    occupied = grid.in_boxes(np.array([o.lo for o in objects]), np.array([o.hi for o in objects]))
    free = (grid.centers()[:, 0] < 0.51) & ~occupied
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -SHELF.support_z]), SHELF.support_z, glo, ghi,
                       EYE, objects, None, VoxelBelief(grid, free, occupied))


def test_with_the_robots_tray_full_the_plan_replaces_one_to_remove_the_box(write_tree):
    """The node reads the tray from the robot's own record (what remove returned)."""
    loaded = load_tree(write_tree("""
        tree: t
        inputs: [belief]
        blackboard: {horizon: 2}
        root: {plan_shelf_search: {k_t: 600, k_v: 20}}
    """))
    record = {"object": 5, "tray_slot": 1, "size": [0.05, 0.05, 0.12], "from": [0.5, 0.2]}
    robot = SimpleNamespace(shelf_tray={0: {**record, "tray_slot": 0}, 1: record})
    loaded.ctx.run.world = SimpleNamespace(tray=TRAY, robot=robot)
    loaded.seed_blackboard()
    bb = py_trees.blackboard.Blackboard
    bb.set("/belief", _deep_box_belief())
    loaded.root.tick_once()
    assert loaded.root.status == Status.SUCCESS, loaded.root.feedback_message
    plan = [Move.from_dict(m) for m in bb.get("/plan")]
    assert [m.kind for m in plan] == ["replace", "remove"] and plan[1].object == 0
    assert plan[0].object in (0, 1) and plan[0].dest_lo[2] == pytest.approx(SHELF.support_z)
    del robot.shelf_tray[0]  # a free slot: the remove at once
    loaded.root.tick_once()
    assert bb.get("/plan")[0]["kind"] == "remove"


def test_a_refused_remove_is_not_planned_again_after_its_fallback_push_succeeded(write_tree):
    """As in the shelf search tree: the remove fails (collision) and the push that falls
    back on the same move succeeds, which clears ``last_failure``. The refusal is kept in
    ``failed_targets``: the next plan does not propose that remove again (episode (6, 2, 9)
    of the shelf experiment re-proposed it)."""
    from bt_clutter.clock import SimClock

    loaded = load_tree(write_tree("""
        tree: t
        inputs: [belief]
        blackboard: {horizon: 1}
        primitives: {remove: testing.scripted, push: testing.scripted}
        root:
          repeat_until:
            max: 2
            condition: failure
            child:
              sequence:
                memory: true
                children:
                  - plan_shelf_search: {k_t: 600, k_v: 20}
                  - for_each:
                      items: plan
                      as: move
                      child:
                        selector:
                          memory: true
                          children:
                            - sequence:
                                memory: true
                                children:
                                  - move_is: {kind: remove}
                                  - primitive: {slot: remove, target: move, fail: collision}
                            - primitive: {slot: push, target: move}
    """))
    robot = SimpleNamespace(shelf_tray={}, clock=SimClock(), moves=0)
    loaded.ctx.run.world = SimpleNamespace(tray=TRAY, robot=robot)
    loaded.seed_blackboard()
    bb = py_trees.blackboard.Blackboard
    bb.set("/belief", _deep_box_belief())
    plans: list[list[dict]] = []
    for _ in range(20):
        loaded.root.tick_once()
        plan = bb.get("/plan") if bb.exists("/plan") else None
        if plan is not None and (not plans or plan is not plans[-1]):
            plans.append(plan)
        if loaded.root.status != Status.RUNNING:
            break
    assert len(plans) == 2
    assert plans[0][0]["kind"] == "remove" and plans[0][0]["object"] == 0
    # Only that remove reveals anything here: with it refused, nothing is left to try.
    assert plans[1] == [] and loaded.root.status == Status.FAILURE
    assert "no valid moves" in [n.feedback_message for n in loaded.root.iterate()]
    assert bb.get("/last_failure") is None  # the fallback push succeeded
    failed = bb.get("/failed_targets")
    assert [(r["slot"], r["reason"]) for r in failed] == [("remove", "collision")]
    assert failed[0]["target"] == plans[0][0]
