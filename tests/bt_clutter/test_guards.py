"""Every node is guarded: an exception is that node's FAILURE and the fallbacks run."""

from __future__ import annotations

import textwrap
from typing import Any

import py_trees
import pytest
from py_trees.common import Status
from test_parity import CASES, statuses  # tests/bt_clutter is on sys.path (rootdir)

from bt_clutter.loader import load_tree
from bt_clutter.nodes.base import Node
from bt_clutter.primitive import Plan
from bt_clutter.registry import Registry, register_node, register_primitive
from bt_clutter.runner import run_tree


@register_node("test_bad_start", doc="Raises in initialise (tests only).")
class BadStart(Node):
    def initialise(self) -> None:
        raise ValueError("cannot start")

    def update(self) -> Status:
        return Status.SUCCESS


@register_node("test_bad_stop", doc="Runs; raises when halted (tests only).")
class BadStop(Node):
    def update(self) -> Status:
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            raise RuntimeError("cannot stop")


@register_node("test_bad_composite", arity="composite", doc="A composite whose tick raises.")
class BadComposite(py_trees.composites.Composite):
    def __init__(self, name: str, ctx: Any, children: list) -> None:
        super().__init__(name=name, children=children)

    def tick(self):
        yield from self.children[0].tick()
        raise KeyError("lost my place")


@register_primitive("test.crashing")
class Crashing:
    """Plans, then its execution raises something that is not a PrimitiveFailure."""

    params: dict = {}

    def plan(self, belief: Any, target: Any) -> Plan:
        return Plan("test.crashing", target, {"waypoints": [[0.4, 0.0, 0.1], [0.5, 0.0, 0.1]]})

    def execute(self, robot: Any, plan: Plan):
        yield
        raise ZeroDivisionError("division by zero")


REGISTRY = Registry.from_entry_points()
REGISTRY.add_plugin("tests", __name__)


def run(write_tree, text: str, **kwargs):
    seen = {}
    summary = run_tree(write_tree(text), registry=REGISTRY,
                       on_tick=lambda tick, loaded: seen.setdefault("run", loaded.ctx.run), **kwargs)
    return summary, seen["run"]


def test_a_py_trees_behaviour_that_raises_fails_and_the_selector_falls_back(write_tree):
    summary, state = run(write_tree, """
        tree: t
        world: clock
        inputs: [/unset]
        root:
          selector:
            - blackboard_to_status: {key: /unset}
            - success: {name: fallback}
    """)
    assert (summary["status"], summary["ticks"], summary["errors"]) == ("success", 1, 1)
    errors = [(e.node, e.message) for e in state.events if e.kind == "error"]
    assert errors == [("selector/blackboard_to_status",
                       "KeyError in update: \"client 'blackboard_to_status' tried to access "
                       "'/unset' but it does not yet exist on the blackboard\"")]


@pytest.mark.parametrize("node", ["test_bad_start", "{test_bad_composite: [success]}"])
def test_exceptions_in_initialise_and_in_a_composite_tick_are_failures(write_tree, node):
    summary, state = run(write_tree, f"""
        tree: t
        world: clock
        root:
          selector:
            - {node}
            - success: {{name: fallback}}
    """)
    assert summary["status"] == "success", summary["reason"]
    assert [e.kind for e in state.events if e.kind == "error"] == ["error"]


def test_an_exception_in_terminate_is_reported_and_the_tree_goes_on(write_tree):
    summary, state = run(write_tree, """
        tree: t
        world: clock
        root:
          parallel:
            policy: success_on_one
            children: [test_bad_stop, {tick_counter: {duration: 2}}]
    """)
    assert summary["status"] == "success"
    assert [e.message for e in state.events if e.kind == "error"] == [
        "RuntimeError in terminate: cannot stop"]


def test_a_primitive_that_crashes_fails_with_reason_error_and_is_counted(write_tree, tmp_path):
    summary, state = run(write_tree, """
        tree: t
        world: clock
        primitives: {work: test.crashing, fine: testing.scripted}
        root:
          sequence:
            - primitive: {slot: fine, fail: empty_grasp}
            - primitive: {slot: work}
    """.replace("- primitive: {slot: fine, fail: empty_grasp}",
                "- failure_is_success: {child: {primitive: {slot: fine, fail: empty_grasp}}}"),
        record=tmp_path / "run.rrd")
    assert summary["status"] == "failure"
    assert summary["reason"] == "error: ZeroDivisionError in execute: division by zero"
    assert py_trees.blackboard.Blackboard.get("/last_failure") == "error"  # not empty_grasp
    assert summary["primitives"]["work"]["failures"] == {"error": 1}
    assert summary["metrics"]["failures"] == 2  # the empty grasp and the crash
    assert summary["errors"] == 1
    from rerun.chunk import RrdReader

    paths = {str(c.entity_path) for c in RrdReader(str(tmp_path / "run.rrd")).stream().to_chunks()}
    # the crashing primitive's plan (its waypoints) and the traceback are in the recording
    assert {"/world/primitive/plan", "/world/primitive/path", "/bt/errors"} <= paths
    assert RrdReader(str(tmp_path / "run.rrd")).blueprints()


def test_guarded_trees_tick_exactly_like_unguarded_ones(write_tree):
    from bt_clutter.guards import guard_tree

    for case, (build, body) in CASES.items():
        text = "tree: parity\nroot:\n" + textwrap.indent(textwrap.dedent(body).strip(), "  ")
        guarded = load_tree(write_tree(text)).root
        guard_tree(guarded, lambda node, exc, where: str(exc))
        assert statuses(guarded, 8) == statuses(build(), 8), case
