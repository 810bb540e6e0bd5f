"""tabletop.clear_view: the arm home through the generic primitive node (recorded, halted,
not counted as a manipulation)."""

from __future__ import annotations

from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any

from bt_clutter.contracts import ArmRobot, HasArm
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.primitives.clear_view import ClearView, ClearViewParams
from bt_clutter.registry import Entry, Registry
from bt_clutter.runner import run_tree
from bt_clutter.testing import ClockWorld

ARM_MEMBERS = ("move_to", "move_through", "transit_to", "wait", "open_gripper",
               "close_gripper", "gripper_width", "ee_pose", "can_reach", "check_lines")


class Arm(SimpleNamespace):
    """An arm that is ``steps`` ticks from home (a robot of the clock world, too)."""

    def __init__(self, world: ClockWorld, steps: int) -> None:
        super().__init__(gripper=PANDA_HAND, bins={}, sort_by="color", steps=steps, halts=0,
                         clock=world.clock, moves=0,
                         **{m: (lambda *a, **k: None) for m in ARM_MEMBERS})

    def at_home(self, tolerance: float = 0.0) -> bool:
        return self.steps == 0

    def go_home(self, lift_to: float = 0.0) -> Iterator[None]:
        while self.steps:
            self.clock.advance(0.1)
            self.steps -= 1
            yield

    def halt(self) -> None:
        self.halts += 1


def test_plans_nothing_and_goes_home_only_when_away() -> None:
    prim = ClearView()
    plan = prim.plan(None, None, ClearViewParams())
    assert plan.primitive == "tabletop.clear_view" and plan.fields() == {}
    world = ClockWorld()
    assert isinstance(Arm(world, 0), ArmRobot)
    assert list(prim.execute(Arm(world, 0), plan)) == []
    away = Arm(world, 3)
    assert len(list(prim.execute(away, plan))) == 3 and away.at_home()
    assert ClearView.requires == (HasArm,)


def test_in_a_tree_it_runs_as_a_slot_and_is_no_manipulation(write_tree) -> None:
    def make(scene: Any, seed: int, gui: bool = False) -> ClockWorld:
        world = ClockWorld(seed)
        world.robot = Arm(world, 4)  # type: ignore[assignment]
        return world

    registry = Registry.from_entry_points()
    registry.replace(Entry("world", "arm_clock", make, provides=(HasArm,), source="tests:arm"))
    path = write_tree("""
        tree: t
        world: arm_clock
        primitives: {clear_view: tabletop.clear_view, work: testing.scripted}
        root:
          sequence:
            - primitive: {slot: work}
            - primitive: {slot: clear_view}
    """)
    summary = run_tree(path, registry=registry)
    assert summary["status"] == "success"
    assert summary["primitives"]["clear_view"]["executions"] == 1
    assert summary["primitives"]["clear_view"]["successes"] == 1
    assert summary["metrics"]["manipulations"] == 1  # the scripted work only
    assert summary["ticks"] == 1 + 4 + 1  # work's one step, four steps home, then done
