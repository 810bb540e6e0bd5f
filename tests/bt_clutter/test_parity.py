"""Trees loaded from YAML tick exactly like the same trees built with py_trees."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import ParallelPolicy, Status

from bt_clutter.clock import SimClock
from bt_clutter.context import RunState
from bt_clutter.loader import load_tree

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


def queue(name: str, statuses: list[Status], eventually: Status | None = None):
    return py_trees.behaviours.StatusQueue(name=name, queue=list(statuses), eventually=eventually)


def statuses(root: py_trees.behaviour.Behaviour, ticks: int, clock: SimClock | None = None,
             dt: float = 0.25) -> list[tuple[str, ...]]:
    """Status of every node after each tick (the whole tree, in iteration order)."""
    trace = []
    for _ in range(ticks):
        root.tick_once()
        if clock is not None:
            clock.advance(dt)
        trace.append(tuple(f"{n.name}={n.status.value}" for n in root.iterate()))
    return trace


def yaml_q(name: str, statuses_: list[str], eventually: str | None = None) -> str:
    ev = f", eventually: {eventually}" if eventually else ""
    return f"{{status_queue: {{name: {name}, queue: [{', '.join(statuses_)}]{ev}}}}}"


CASES = {
    "sequence_memory": (
        lambda: py_trees.composites.Sequence("root", memory=True, children=[
            queue("a", [R, S], S), queue("b", [F, S], S), queue("c", [S], S)]),
        f"""
        sequence:
          name: root
          memory: true
          children:
            - {yaml_q("a", ["running", "success"], "success")}
            - {yaml_q("b", ["failure", "success"], "success")}
            - {yaml_q("c", ["success"], "success")}
        """,
    ),
    "sequence_no_memory": (
        lambda: py_trees.composites.Sequence("root", memory=False, children=[
            queue("a", [S, S, F, S], S), queue("b", [R, R, S], S)]),
        f"""
        sequence:
          name: root
          memory: false
          children:
            - {yaml_q("a", ["success", "success", "failure", "success"], "success")}
            - {yaml_q("b", ["running", "running", "success"], "success")}
        """,
    ),
    "selector_memory": (
        lambda: py_trees.composites.Selector("root", memory=True, children=[
            queue("a", [F, S], F), queue("b", [R, R, F], S), queue("c", [S], S)]),
        f"""
        selector:
          name: root
          memory: true
          children:
            - {yaml_q("a", ["failure", "success"], "failure")}
            - {yaml_q("b", ["running", "running", "failure"], "success")}
            - {yaml_q("c", ["success"], "success")}
        """,
    ),
    "selector_no_memory": (
        lambda: py_trees.composites.Selector("root", memory=False, children=[
            queue("a", [F, F, S, F], F), queue("b", [R, R, R, S], S)]),
        f"""
        selector:
          name: root
          memory: false
          children:
            - {yaml_q("a", ["failure", "failure", "success", "failure"], "failure")}
            - {yaml_q("b", ["running", "running", "running", "success"], "success")}
        """,
    ),
    "parallel_all": (
        lambda: py_trees.composites.Parallel("root", policy=ParallelPolicy.SuccessOnAll(
            synchronise=True), children=[queue("a", [R, S], S), queue("b", [R, R, R, S], S)]),
        f"""
        parallel:
          name: root
          policy: success_on_all
          synchronise: true
          children:
            - {yaml_q("a", ["running", "success"], "success")}
            - {yaml_q("b", ["running", "running", "running", "success"], "success")}
        """,
    ),
    "parallel_one": (
        lambda: py_trees.composites.Parallel("root", policy=ParallelPolicy.SuccessOnOne(),
                                             children=[queue("a", [R, R, S], S),
                                                       queue("b", [R, F], F)]),
        f"""
        parallel:
          name: root
          policy: success_on_one
          children:
            - {yaml_q("a", ["running", "running", "success"], "success")}
            - {yaml_q("b", ["running", "failure"], "failure")}
        """,
    ),
    "retry": (
        lambda: py_trees.decorators.Retry("root", child=queue("a", [F, R, F, S], S),
                                          num_failures=3),
        f"""
        retry:
          name: root
          attempts: 3
          child: {yaml_q("a", ["failure", "running", "failure", "success"], "success")}
        """,
    ),
    "repeat_inverter_oneshot": (
        lambda: py_trees.decorators.OneShot(
            "root", policy=py_trees.common.OneShotPolicy.ON_COMPLETION,
            child=py_trees.decorators.Repeat(
                "rep", num_success=2,
                child=py_trees.decorators.Inverter("inv", child=queue("a", [F, R, F, S], F)))),
        f"""
        one_shot:
          name: root
          child:
            repeat:
              name: rep
              successes: 2
              child:
                inverter:
                  name: inv
                  child: {yaml_q("a", ["failure", "running", "failure", "success"], "failure")}
        """,
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_yaml_tree_ticks_like_hand_built(case, write_tree):
    build, body = CASES[case]
    text = "tree: parity\nroot:\n" + "\n".join("  " + line for line in
                                                __import__("textwrap").dedent(body).strip().splitlines())
    loaded = load_tree(write_tree(text))
    expected = statuses(build(), 8)
    assert statuses(loaded.root, 8) == expected
    assert any("RUNNING" in s for step in expected for s in step)  # non-trivial trace


def test_timeout_counts_simulated_time_like_py_trees_timeout(write_tree, monkeypatch):
    """Against py_trees' own Timeout with its clock replaced by the simulated one."""
    path = write_tree("""
        tree: t
        root:
          timeout:
            name: root
            seconds: 1.0
            child: {running: {name: work}}
    """)
    run = RunState()
    loaded = load_tree(path, run=run)
    hand_clock = SimClock()
    monkeypatch.setattr(py_trees.decorators.time, "monotonic", lambda: hand_clock.now)
    hand = py_trees.decorators.Timeout("root", child=py_trees.behaviours.Running(name="work"),
                                       duration=1.0)
    got = statuses(loaded.root, 7, run.clock)
    assert got == statuses(hand, 7, hand_clock)
    # 0.25 s per tick: the child has run exactly 1.0 s on tick 5, which is not longer
    # than 1.0 s; it fails on tick 6 (1.25 s) and restarts on tick 7.
    assert [step[-1] for step in got] == ["root=RUNNING"] * 5 + ["root=FAILURE", "root=RUNNING"]


def test_subtree_include_ticks_like_inline(write_tree):
    write_tree("""
        tree: sub
        params: {first: failure}
        root:
          selector:
            name: sub
            memory: true
            children:
              - {status_queue: {name: a, queue: [$first, success], eventually: success}}
              - {status_queue: {name: b, queue: [running, success], eventually: success}}
    """, name="sub.yaml")
    path = write_tree("""
        tree: main
        root:
          sequence:
            name: root
            memory: true
            children:
              - include: {file: sub.yaml, params: {first: failure}}
              - success: {name: done}
    """)
    hand = py_trees.composites.Sequence("root", memory=True, children=[
        py_trees.composites.Selector("sub", memory=True, children=[
            queue("a", [F, S], S), queue("b", [R, S], S)]),
        py_trees.behaviours.Success(name="done")])
    assert statuses(load_tree(path).root, 5) == statuses(hand, 5)
