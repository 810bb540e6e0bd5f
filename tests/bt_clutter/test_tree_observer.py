"""The event log says exactly what happened: every transition, in order, by unique path."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from bt_clutter.nodes.base import Node
from bt_clutter.registry import Registry, register_node
from bt_clutter.runner import run_tree


@register_node("test_append", reads=("items",), writes=("items",),
               doc="Append to the list in blackboard `items`, in place (tests only).")
class Append(Node):
    def update(self) -> Status:
        self.read("items").append(len(self.read("items")))
        return Status.SUCCESS


@register_node("test_put_brick", writes=("brick",),
               doc="Write a perceived brick to the blackboard (tests only).")
class PutBrick(Node):
    def update(self) -> Status:
        import numpy as np

        from bt_clutter.beliefs.table import Brick

        points = np.zeros((300, 3))
        self.write("brick", Brick(id=4, region=0, points=points, colors=points,
                                  centroid=np.array([0.5, -0.02, 0.0096]), yaw=0.25,
                                  extent=np.array([0.0318, 0.0318, 0.0192]), top_z=0.0192,
                                  color="green", size="2x2"))
        return Status.SUCCESS


REGISTRY = Registry.from_entry_points()
REGISTRY.add_plugin("tests", __name__)


def events_of(summary_run):
    return [(e.tick, e.kind, e.node, e.message) for e in summary_run.events]


def run(write, text, **kwargs):
    """Run the tree ``write(text)`` writes (write_tree or clock_tree); the summary and the
    RunState (events, transitions) through on_tick."""
    seen = {}

    def keep(tick, loaded):
        seen["run"] = loaded.ctx.run

    summary = run_tree(write(text), on_tick=keep, registry=REGISTRY, **kwargs)
    return summary, seen["run"]


def test_for_each_child_succeeding_three_times_is_three_events(write_tree):
    _, state = run(write_tree, """
        tree: t
        world: clock
        blackboard: {items: [1, 2, 3]}
        root:
          for_each: {name: each, items: items, as: item, child: {success: {name: step}}}
    """)
    assert [(e.tick, e.kind, e.node) for e in state.events] == [
        (1, "started", "each"), (1, "succeeded", "each/step"),
        (2, "succeeded", "each/step"),
        (3, "succeeded", "each/step"), (3, "succeeded", "each"),
    ]
    steps = [(t.tick, t.previous, t.status) for t in state.transitions if t.node == "each/step"]
    assert steps == [(1, "INVALID", "SUCCESS"), (2, "SUCCESS", "SUCCESS"), (3, "SUCCESS", "SUCCESS")]


def test_failures_on_consecutive_ticks_are_each_logged(clock_tree):
    _, state = run(clock_tree, """
          retry:
            name: try
            attempts: 3
            child: {primitive: {name: plan, slot: work, fail: no_target, fail_in_plan: true}}
    """)
    failed = [(e.tick, e.node, e.message) for e in state.events if e.kind == "failed"]
    assert failed == [(1, "try/plan", "no_target: scripted planning failure"),
                      (2, "try/plan", "no_target: scripted planning failure"),
                      (3, "try/plan", "no_target: scripted planning failure"),
                      (3, "try", "final failure [status: 3 failure from 3]")]


def test_events_follow_time_and_carry_the_time_they_happened(clock_tree):
    _, state = run(clock_tree, """
          repeat_until:
            name: loop
            max: 2
            condition: {failure: {name: done}}
            child: {primitive: {name: work, slot: work, steps: 2, dt: 0.5}}
    """)
    # The loop starts before its condition fails; the work starts (plans) at 0.0 s,
    # before its first step moves the clock; it succeeds on tick 3 at 1.0 s, before
    # that tick's idle 0.05 s.
    assert [(e.tick, round(e.sim_time, 6), e.kind, e.node) for e in state.events] == [
        (1, 0.0, "started", "loop"),
        (1, 0.0, "failed", "loop/done"),
        (1, 0.0, "started", "loop/work"),
        (3, 1.0, "succeeded", "loop/work"),
        (4, 1.05, "failed", "loop/done"),
        (4, 1.05, "started", "loop/work"),
        (6, 2.05, "succeeded", "loop/work"),
        (7, 2.1, "failed", "loop/done"),
        (7, 2.1, "failed", "loop"),
    ]
    assert state.events[-1].message == "no progress after 2 iterations"


def test_default_names_get_unique_paths(write_tree):
    _, state = run(write_tree, """
        tree: t
        world: clock
        root:
          selector:
            - sequence: [failure]
            - sequence: [success]
    """)
    nodes = {e.node for e in state.events}
    assert {"selector/sequence[1]/failure", "selector/sequence[2]/success"} <= nodes
    text = [e.text() for e in state.events]
    assert text == ["[failed] failure: failure   (in selector/sequence[1])",
                    "[failed] sequence[1]   (in selector)",
                    "[succeeded] success   (in selector/sequence[2])",
                    "[succeeded] sequence[2]   (in selector)",
                    "[succeeded] selector"]


def test_blackboard_changes_are_recorded_by_value(write_tree, tmp_path):
    from rerun.chunk import RrdReader

    rrd = tmp_path / "run.rrd"
    run(write_tree, """
        tree: t
        world: clock
        blackboard: {items: []}
        root:
          sequence: {memory: false, children: [test_append, {running: {}}]}
    """, record=rrd, max_ticks=3)
    logged = [chunk for chunk in RrdReader(str(rrd)).stream().to_chunks()
              if str(chunk.entity_path) == "/blackboard/items"]
    # One list object, appended to in place on every tick: logged every tick.
    assert sum(chunk.num_rows for chunk in logged) == 3


def test_snapshot_shows_composites_and_no_stale_messages(write_tree):
    from bt_clutter.loader import load_tree
    from bt_clutter.snapshot import render_tree

    loaded = load_tree(write_tree("""
        tree: t
        blackboard: {gain: 0}
        root:
          repeat_until:
            name: loop
            max: 9
            condition: {condition: {name: has gain, key: gain}}
            child: {set: {key: gain, value: 1}}
    """))
    loaded.seed_blackboard()
    loaded.root.tick_once()   # condition fails: "gain is 0"
    loaded.root.tick_once()   # condition holds now
    condition = loaded.root.children[0]
    assert condition.status == Status.SUCCESS and condition.feedback_message == "gain is 0"
    types = {id(n): loaded.info[id(n)].type for n in loaded.root.iterate()}
    assert render_tree(loaded.root, types).splitlines() == [
        "✓ loop  (repeat_until)",
        "├── ✓ has gain  (condition)",
        "└── ✓ set",
    ]
    # py_trees' own display keeps the stale reason and draws repeat_until as a leaf
    shown = py_trees.display.unicode_tree(loaded.root, show_status=True)
    assert "gain is 0" in shown


def test_blackboard_objects_are_recorded_as_structured_values(write_tree, tmp_path):
    from rerun.chunk import RrdReader

    rrd = tmp_path / "run.rrd"
    run(write_tree, """
        tree: t
        world: clock
        root: test_put_brick
    """, record=rrd)
    texts = [text for chunk in RrdReader(str(rrd)).stream().to_chunks()
             if str(chunk.entity_path) == "/blackboard/brick"
             for text in chunk.to_record_batch().column("TextLog:text").to_pylist()]
    assert len(texts) == 1
    text = str(texts[0])
    assert "<Brick>" not in text
    assert "centroid: [0.5, -0.02, 0.0096]" in text and "color: green" in text and "size: 2x2" in text
