"""Project control-flow and generic nodes, ticked directly."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from bt_clutter.context import RunState
from bt_clutter.loader import load_tree
from bt_clutter.runner import run_tree


def tick(loaded, n):
    loaded.seed_blackboard()
    out = []
    for _ in range(n):
        loaded.root.tick_once()
        out.append(loaded.root.status)
    return out


def test_repeat_until_stops_when_condition_holds(write_tree):
    loaded = load_tree(write_tree("""
        tree: t
        blackboard: {n: 0}
        root:
          repeat_until:
            max: 10
            condition: {condition: {key: n, op: ">=", value: 3}}
            child: {increment: {key: n}}
    """))
    statuses = tick(loaded, 4)
    assert statuses == [Status.RUNNING] * 3 + [Status.SUCCESS]
    assert py_trees.blackboard.Blackboard.get("/n") == 3  # the body never ran a 4th time


def test_repeat_until_gives_up_after_max_iterations(write_tree):
    loaded = load_tree(write_tree("""
        tree: t
        root:
          repeat_until: {max: 2, condition: failure, child: success}
    """))
    assert tick(loaded, 3)[-1] == Status.FAILURE
    assert loaded.root.feedback_message == "no progress after 2 iterations"


def test_repeat_until_fails_when_body_fails(write_tree):
    loaded = load_tree(write_tree("""
        tree: t
        root:
          repeat_until: {condition: failure, child: {status_queue: {queue: [running, failure]}}}
    """))
    assert tick(loaded, 2) == [Status.RUNNING, Status.FAILURE]


def test_for_each_visits_items_and_skips_empty_lists(write_tree):
    loaded = load_tree(write_tree("""
        tree: t
        blackboard: {items: [1, 2, 3], none: [], total: 0, seen: 0}
        root:
          sequence:
            - for_each:
                items: none
                as: seen
                child: failure         # never ticked: an empty list succeeds
            - for_each:
                items: items
                as: item
                child: {increment: {key: total}}
    """))
    statuses = tick(loaded, 3)
    assert statuses == [Status.RUNNING, Status.RUNNING, Status.SUCCESS]
    assert py_trees.blackboard.Blackboard.get("/total") == 3
    assert py_trees.blackboard.Blackboard.get("/item") == 3


def test_for_each_fails_with_its_child(write_tree):
    loaded = load_tree(write_tree("""
        tree: t
        blackboard: {items: [1, 2]}
        root:
          for_each: {items: items, as: item, child: {condition: {key: item, op: "<", value: 2}}}
    """))
    assert tick(loaded, 2) == [Status.RUNNING, Status.FAILURE]
    assert loaded.root.feedback_message == "item is 2"


def test_increment_respects_max(write_tree):
    loaded = load_tree(write_tree("""
        tree: t
        blackboard: {h: 2}
        root: {increment: {key: h, by: 1, max: 3}}
    """))
    assert tick(loaded, 2) == [Status.SUCCESS, Status.FAILURE]
    assert py_trees.blackboard.Blackboard.get("/h") == 3


def test_primitive_plan_failure_is_a_reasoned_failure(clock_tree):
    summary = run_tree(clock_tree("""
          selector:
            - primitive: {slot: pick_drop, fail: unreachable, fail_in_plan: true}
            - condition: {key: last_failure, op: "==", value: unreachable}
    """, slot="pick_drop"))
    assert summary["status"] == "success"
    stats = summary["primitives"]["pick_drop"]
    assert stats["executions"] == 0 and stats["plan_failures"] == 1
    assert stats["failures"] == {"unreachable": 1}


def test_subtree_scope_and_remap(write_tree):
    write_tree("""
        tree: counter
        params: {by: 1}
        blackboard: {count: 0}
        root:
          sequence:
            - increment: {key: count, by: $by}
            - set: {key: result, value: done}
    """, name="counter.yaml")
    path = write_tree("""
        tree: main
        blackboard: {outer: 0}
        root:
          sequence:
            - include: {file: counter.yaml, params: {by: 5}, scope: c1, remap: {result: /r1}}
            - include: {file: counter.yaml, params: {by: 2}, scope: c2}
    """)
    loaded = load_tree(path, run=RunState())
    loaded.seed_blackboard()
    loaded.root.tick_once()
    bb = py_trees.blackboard.Blackboard
    assert loaded.root.status == Status.SUCCESS
    assert (bb.get("/c1/count"), bb.get("/c2/count")) == (5, 2)
    assert bb.get("/r1") == "done" and bb.get("/c2/result") == "done"


def test_condition_in_takes_a_list_of_values(write_tree):
    def holds(op: str, value: str) -> Status:
        loaded = load_tree(write_tree(f"""
            tree: t
            blackboard: {{last_failure: {value}}}
            root:
              condition: {{key: last_failure, op: "{op}", value: [blocked, collision]}}
        """))
        return tick(loaded, 1)[0]

    assert holds("in", "collision") == Status.SUCCESS
    assert holds("in", "unreachable") == Status.FAILURE
    assert holds("not in", "unreachable") == Status.SUCCESS
    assert holds("not in", "blocked") == Status.FAILURE
