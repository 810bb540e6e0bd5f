"""The find-brick nodes on hand-made beliefs (bt_clutter.tasks.finding), without a simulator."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import py_trees
import pytest
from py_trees.common import Status
from synthetic import make_brick

from bt_clutter.beliefs.table import Region, RegionState, TableBelief
from bt_clutter.context import Context, RunState
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.primitives.choices import SpreadChoice, TumbleChoice
from bt_clutter.primitives.spread import Spread
from bt_clutter.primitives.tumble import Tumble
from bt_clutter.tasks.finding import ChooseHidingPerturbation, DescribedBinned, FindDescribed
from bt_clutter.tasks.sorting import MAX_BRICKS

DESCRIPTION = {"color": "red", "size": "2x4"}
CHOICE = {"into": "perturbation", "kind": "perturbation_kind", "spread_slot": "spread",
          "tumble_slot": "tumble", "max_bricks": MAX_BRICKS, "match_weight": 3.0,
          "colour_weight": 1.0, "hidden_weight": 1.0}


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


ARM_MEMBERS = ("halt", "move_to", "move_through", "transit_to", "go_home", "at_home", "wait",
               "open_gripper", "close_gripper", "gripper_width", "ee_pose", "check_lines")


def context(reach=lambda pos, yaw: True) -> Context:
    robot = SimpleNamespace(gripper=PANDA_HAND, bins={}, sort_by="color", can_reach=reach,
                            **{m: (lambda *a, **k: None) for m in ARM_MEMBERS})
    run = RunState(world=SimpleNamespace(robot=robot),  # type: ignore[arg-type]
                   primitives={"spread": Spread(), "tumble": Tumble()})
    return Context(run=run)


def belief_of(groups):
    """One region per group of bricks (their ``region`` set to the group's index)."""
    bricks, regions = [], []
    for rid, (state, group) in enumerate(groups):
        for b in group:
            b.region = rid
        pts = np.concatenate([b.points for b in group])
        regions.append(Region(rid, state, [b.id for b in group], pts.min(0), pts.max(0), pts))
        bricks += group
    return TableBelief(0.0, 0.0, bricks, regions, np.concatenate([r.points for r in regions]))


def write(ctx, key, value):
    node = FindDescribed("writer", ctx, **DESCRIPTION, into="unused", known_size=True)
    node.bb.register_key(key=key, access=py_trees.common.Access.WRITE)
    node.bb.set(key, value)


def tick(node):
    node.tick_once()
    return node.status


def test_find_described_takes_a_pickable_match_and_names_the_pickable_bricks():
    ctx = context()
    belief = belief_of([(RegionState.UNCLUTTERED, [make_brick(0, "2x4", 0.45, 0.1, color="red")]),
                        (RegionState.UNCLUTTERED, [make_brick(1, "2x2", 0.45, -0.1, color="red")])])
    write(ctx, "/belief", belief)
    node = FindDescribed("find", ctx, **DESCRIPTION, into="grasp", known_size=True)
    assert tick(node) == Status.SUCCESS
    assert node.read("grasp").brick == 0
    assert node.read("pickable_ids") == [0, 1]
    # A red 2x2 is not a red 2x4.
    other = FindDescribed("find2", ctx, color="red", size="2x2", into="grasp2", known_size=True)
    assert tick(other) == Status.SUCCESS and other.read("grasp2").brick == 1
    missing = FindDescribed("find3", ctx, color="blue", size="2x4", into="grasp3", known_size=True)
    assert tick(missing) == Status.FAILURE and missing.feedback_message == "no blue 2x4 in view"


def test_a_covered_match_is_seen_but_not_pickable():
    ctx = context()
    pile = [make_brick(0, "2x4", 0.45, 0.0, color="red"),
            make_brick(1, "2x2", 0.45, 0.0, color="blue", level=1)]
    write(ctx, "/belief", belief_of([(RegionState.PILED, pile)]))
    node = FindDescribed("find", ctx, **DESCRIPTION, into="grasp", known_size=True)
    assert tick(node) == Status.FAILURE
    assert node.feedback_message == "a red 2x4 is seen but not pickable"
    assert node.read("pickable_ids") == [1]


def test_the_hiding_perturbation_digs_in_the_pile_not_in_the_clutter():
    ctx = context()
    # Region 0: a pile (a 2x4 on a 2x4); region 1: two bricks side by side, one layer.
    pile = [make_brick(0, "2x4", 0.45, 0.12, color="blue"),
            make_brick(1, "2x4", 0.45, 0.12, color="green", level=1)]
    flat = [make_brick(2, "2x4", 0.45, -0.12, color="yellow"),
            make_brick(3, "2x4", 0.45, -0.12 + 0.0328, color="green")]
    write(ctx, "/belief", belief_of([(RegionState.PILED, pile), (RegionState.CLUTTERED, flat)]))
    write(ctx, "/pickable_ids", [1])
    node = ChooseHidingPerturbation("hide", ctx, **DESCRIPTION, **CHOICE)
    assert tick(node) == Status.SUCCESS
    assert node.read("hiding_region") == 0
    choice = node.read("perturbation")
    assert isinstance(choice, SpreadChoice | TumbleChoice) and choice.region.id == 0
    assert node.read("perturbation_kind") in ("spread", "tumble")


def test_no_hiding_place_or_no_reach_fails():
    flat = [make_brick(0, "2x4", 0.45, 0.0, color="yellow"),
            make_brick(1, "2x4", 0.45, 0.0328, color="green")]
    ctx = context()
    write(ctx, "/belief", belief_of([(RegionState.CLUTTERED, flat)]))
    node = ChooseHidingPerturbation("hide", ctx, **DESCRIPTION, **CHOICE)
    assert tick(node) == Status.FAILURE
    assert node.feedback_message == "no region can hide a red 2x4"
    pile = [make_brick(0, "2x4", 0.45, 0.0, color="blue"),
            make_brick(1, "2x4", 0.45, 0.0, color="green", level=1)]
    ctx = context(reach=lambda pos, yaw: False)
    write(ctx, "/belief", belief_of([(RegionState.PILED, pile)]))
    node = ChooseHidingPerturbation("hide", ctx, **DESCRIPTION, **CHOICE)
    assert tick(node) == Status.FAILURE
    assert "no reachable perturbation of the 1 region(s)" in node.feedback_message


def test_described_binned_trusts_a_successful_pick_of_a_perceived_match_once():
    ctx = context()
    first = DescribedBinned("a", ctx, **DESCRIPTION)
    second = DescribedBinned("b", ctx, **DESCRIPTION)
    assert ctx.run.metrics["binned_sensed"] == 0
    write(ctx, "/last_outcome", {"brick": 2, "label": "red", "color": "red", "size": "2x2"})
    assert tick(first) == Status.FAILURE
    write(ctx, "/last_outcome", {"brick": 3, "label": "red", "color": "red", "size": "2x4"})
    assert tick(first) == Status.SUCCESS and ctx.run.metrics["binned_sensed"] == 1
    # A later outcome (a spread's) does not undo it, for any node of the run.
    write(ctx, "/last_outcome", {"pushed": 1})
    assert tick(second) == Status.SUCCESS


def test_a_pickable_match_of_guessed_size_is_no_find_unless_allowed():
    # its top face partly hidden (perception.bricks.size_known): the size is a guess
    ctx = context()
    guessed = make_brick(0, "2x4", 0.45, 0.1, color="red")
    guessed.size_known = False
    write(ctx, "/belief", belief_of([(RegionState.UNCLUTTERED, [guessed])]))
    node = FindDescribed("find", ctx, **DESCRIPTION, into="grasp", known_size=True)
    assert tick(node) == Status.FAILURE
    assert node.feedback_message == ("a red 2x4 is pickable but its size is only a guess (its "
                                     "top face is partly hidden)")
    lenient = FindDescribed("find2", ctx, **DESCRIPTION, into="grasp2", known_size=False)
    assert tick(lenient) == Status.SUCCESS and lenient.read("grasp2").brick == 0
