"""Load hooks and world capabilities: checks a node kind contributes, what a node or a
primitive requires of the world, which world a pipeline perceives."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest
from py_trees.common import Status

from bt_clutter.context import Context, RunState
from bt_clutter.contracts import (
    ArmRobot,
    CapabilityError,
    HasArm,
    HasFrontReach,
    HasTray,
    satisfies,
)
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.domain.shelf import TRAY
from bt_clutter.loader import load_tree
from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.registry import Entry, Registry
from bt_clutter.runner import RunError, run_tree
from bt_clutter.testing import ClockWorld
from bt_clutter.yamlsrc import SourceFileError

# Every member of ArmRobot: a fake arm needs them all to count as one.
ARM_MEMBERS = ("halt", "move_to", "move_through", "transit_to", "go_home", "at_home", "wait",
               "open_gripper", "close_gripper", "gripper_width", "ee_pose", "can_reach",
               "check_lines")


def fake_arm(**methods: Any) -> SimpleNamespace:
    arm = SimpleNamespace(gripper=PANDA_HAND, bins={}, sort_by="color",
                          **{m: (lambda *a, **k: None) for m in ARM_MEMBERS})
    for name, fn in methods.items():
        setattr(arm, name, fn)
    return arm


class Even(Node):
    """A leaf whose kind checks at load time that ``n`` is even."""

    def update(self) -> Status:
        return Status.SUCCESS


def even_hook(load: Any) -> None:
    if load.params["n"] % 2:
        load.problem(load.value("n"), f"{load.what}: n={load.params['n']} is odd")


def broken_hook(load: Any) -> None:
    raise RuntimeError("hook bug")


def registry_with(*entries: Entry) -> Registry:
    reg = Registry.from_entry_points()
    for entry in entries:
        reg.replace(entry)
    return reg


def problems_of(path: Any, **kwargs: Any) -> list[tuple[int, int, str]]:
    with pytest.raises(SourceFileError) as exc:
        load_tree(path, **kwargs)
    return [(p.line, p.col, p.message) for p in exc.value.problems]


# ------------------------------------------------------------------ hooks


def test_a_hook_contributed_check_fires_at_the_value_it_names(write_tree):
    reg = registry_with(Entry("node", "even", Even, params={"n": Param(int, 0)},
                              on_load=even_hook, source="tests:even"))
    path = write_tree("""
        tree: t
        root:
          sequence:
            - even: {n: 2}
            - even:
                n: 3
    """)
    assert problems_of(path, registry=reg) == [(6, 12, "node 'even': n=3 is odd")]
    ok = write_tree("tree: t\nroot: {even: {n: 4}}\n", name="ok.yaml")
    assert load_tree(ok, registry=reg).root.name == "even"


def test_a_hook_that_raises_is_a_problem_at_the_node_not_a_traceback(write_tree):
    reg = registry_with(Entry("node", "even", Even, params={"n": Param(int, 0)},
                              on_load=broken_hook, source="tests:even"))
    path = write_tree("tree: t\nroot:\n  sequence:\n    - even: {n: 1}\n")
    assert problems_of(path, registry=reg) == [
        (4, 7, "node 'even': its load check raised RuntimeError: hook bug")]


def test_the_primitive_nodes_hook_checks_options_against_the_bound_primitive(write_tree):
    path = write_tree("""
        tree: t
        primitives: {spread: testing.scripted}
        root:
          sequence:
            - primitive: {slot: spread, stepz: 2}
            - primitive: {slot: tumble}
    """)
    assert problems_of(path) == [
        (5, 33, "primitive slot 'spread' has no parameter 'stepz' (did you mean 'steps'?); "
                "its parameters: steps, dt, fail, fail_in_plan, outcomes"),
        (6, 25, "primitive slot 'tumble' is not bound; bind it under 'primitives:' "
                "(bound slots: spread)")]


# ------------------------------------------------------------------ requires / provides


def test_a_node_requiring_a_capability_the_world_lacks_is_refused_at_its_position(write_tree):
    path = write_tree("""
        tree: t
        world: clock
        inputs: [belief]
        root:
          sequence:
            - success
            - list_pickable: {into: grasps}
    """)
    ((line, col, message),) = problems_of(path)
    assert (line, col) == (7, 7)
    assert message == ("node 'list_pickable' needs a world that provides HasArm (a world whose "
                       "robot is an arm with a parallel gripper); world 'clock' does not (it "
                       "provides: none)")


def test_a_primitive_requiring_an_arm_is_refused_where_it_is_bound(write_tree):
    path = write_tree("""
        tree: t
        world: {type: grid}
        primitives:
          relocate: grid.relocate
          spread: panda.spread
        root: {primitive: {slot: relocate}}
    """)
    ((line, col, message),) = problems_of(path)
    assert (line, col) == (5, 11)
    assert message.startswith("primitive 'panda.spread' (slot 'spread') needs a world that "
                              "provides HasArm") and "world 'grid' does not" in message
    # from the command line: the problem points there
    with pytest.raises(SourceFileError) as exc:
        load_tree(path, primitives={"relocate": "panda.relocate"})
    cli = [p for p in exc.value.problems if "'panda.relocate'" in p.message]
    assert [(p.file, p.line, p.col) for p in cli] == [("<command line>", 1, 1)]
    assert cli[0].message.startswith("primitive 'panda.relocate' (slot 'relocate') needs")


def test_without_a_world_nothing_is_checked_and_a_world_that_provides_it_loads(write_tree):
    text = "tree: t\n{world}inputs: [belief]\nroot: {{list_pickable: {{}}}}\n"
    load_tree(write_tree(text.format(world="")))
    load_tree(write_tree(text.format(world="world: tabletop\n"), name="arm.yaml"))


def test_a_world_that_lacks_what_it_declares_is_a_run_error(write_tree):
    reg = registry_with(Entry("world", "clock", lambda scene, seed, gui=False: ClockWorld(seed),
                              provides=(HasTray,), source="tests:clock"))
    path = write_tree("tree: t\nworld: clock\nroot: success\n")
    with pytest.raises(RunError, match="declares HasTray but the world it built"):
        run_tree(path, registry=reg)


# ------------------------------------------------------------------ typed access


def test_world_as_gives_the_world_typed_or_names_what_is_missing():
    arm_world = SimpleNamespace(robot=fake_arm())
    ctx = Context(run=RunState(world=arm_world))  # type: ignore[arg-type]
    assert ctx.world_as(HasArm).robot.gripper is PANDA_HAND
    assert ctx.world_if(HasTray) is None
    with pytest.raises(CapabilityError, match="provides HasFrontReach"):
        ctx.world_as(HasFrontReach)
    with pytest.raises(CapabilityError, match="no world"):
        Context(run=RunState()).world_as(HasArm)


def test_capabilities_check_the_types_of_their_members():
    assert satisfies(SimpleNamespace(tray=TRAY, robot=None), HasTray)
    assert not satisfies(SimpleNamespace(tray="a tray", robot=None), HasTray)
    assert not satisfies(SimpleNamespace(robot=SimpleNamespace(gripper=PANDA_HAND)), HasArm)
    assert isinstance(fake_arm(), ArmRobot) and satisfies(ClockWorld(), HasArm) is False


# ------------------------------------------------------------------ pipelines and worlds


def test_a_tabletop_pipeline_in_a_shelf_world_tree_is_refused_at_the_pipeline(write_tree):
    path = write_tree("""
        tree: t
        world: {type: shelf, objects: 3}
        root:
          sequence:
            - observe: {pipeline: shelf}
            - observe: {pipeline: tabletop}
    """)
    ((line, col, message),) = problems_of(path)
    assert (line, col) == (6, 27)
    assert message.startswith("perception pipeline 'tabletop' reads the observations of world "
                              "'tabletop' only, not those of world 'shelf';")


def test_rebinding_the_world_checks_the_pipelines_against_the_new_world():
    messages = [m for *_, m in problems_of("shelf_search", world="grid")
                if "perception pipeline" in m]
    assert len(messages) == 3
    assert all("not those of world 'grid' (--world)" in m for m in messages)
