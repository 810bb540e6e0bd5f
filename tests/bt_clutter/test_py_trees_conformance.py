"""Conformance with py_trees: every public class and idiom has a YAML name and ticks like it."""

from __future__ import annotations

import inspect
import itertools
import operator
import textwrap

import py_trees
import py_trees.timers
import pytest
from py_trees.common import ComparisonExpression, Status

from bt_clutter.context import RunState
from bt_clutter.loader import load_tree
from bt_clutter.registry import default_registry
from bt_clutter.runner import run_tree
from bt_clutter.seeds import Streams

ABSTRACT = {py_trees.behaviour.Behaviour, py_trees.composites.Composite,
            py_trees.decorators.Decorator}


def py_trees_public() -> dict[str, object]:
    """Every public behaviour class and idiom py_trees offers, by qualified name."""
    found: dict[str, object] = {}
    for module in (py_trees.behaviours, py_trees.composites, py_trees.decorators, py_trees.timers):
        for name, cls in inspect.getmembers(module, inspect.isclass):
            if (cls.__module__ == module.__name__ and not name.startswith("_")
                    and issubclass(cls, py_trees.behaviour.Behaviour) and cls not in ABSTRACT):
                found[f"{module.__name__}.{name}"] = cls
    for name, fn in inspect.getmembers(py_trees.idioms, inspect.isfunction):
        if fn.__module__ == py_trees.idioms.__name__ and not name.startswith("_"):
            found[f"py_trees.idioms.{name}"] = fn
    return found


def test_every_py_trees_class_and_idiom_has_a_yaml_name():
    covered = {wrapped for entry in default_registry().entries("node").values()
               for wrapped in getattr(entry.target, "wraps", ())}
    public = py_trees_public()
    assert len(public) > 30
    missing = sorted(name for name, thing in public.items() if thing not in covered)
    assert not missing, f"py_trees offers these without a YAML name: {missing}"


def statuses(root, ticks, before_tick=None):
    trace = []
    for tick in range(ticks):
        if before_tick is not None:
            before_tick(tick)
        root.tick_once()
        trace.append(tuple(f"{n.name}={n.status.value}" for n in root.iterate()))
    return trace


def load(write_tree, body: str, header: str = "", run=None):
    text = ("tree: t\n" + header + "root:\n"
            + textwrap.indent(textwrap.dedent(body).strip(), "  ") + "\n")
    loaded = load_tree(write_tree(text), run=run)
    loaded.seed_blackboard()
    return loaded


def queue(name, items, eventually=Status.SUCCESS):
    return py_trees.behaviours.StatusQueue(name=name, queue=list(items), eventually=eventually)


S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


def test_eternal_guard_takes_a_subtree_and_ticks_like_the_py_trees_demo(write_tree):
    # The issue's tree: py_trees' EternalGuard class would want a callable here.
    loaded = load(write_tree, """
        eternal_guard:
          name: guard
          condition: {status_queue: {name: c, queue: [success, success, failure, success], eventually: success}}
          child:
            sequence:
              name: task
              memory: true
              children: [{status_queue: {name: w1, queue: [running, success], eventually: success}}, {running: {name: w2}}]
    """)
    # py_trees' eternal-guard demo: a sequence without memory, conditions first.
    hand = py_trees.composites.Sequence("guard", memory=False, children=[
        queue("c", [S, S, F, S]),
        py_trees.composites.Sequence("task", memory=True, children=[
            queue("w1", [R, S]), py_trees.behaviours.Running(name="w2")])])
    got = statuses(loaded.root, 6)
    assert got == statuses(hand, 6)
    # tick 3: the condition fails, the running task is stopped (INVALID), the guard fails
    assert got[2] == ("c=FAILURE", "w1=INVALID", "w2=INVALID", "task=INVALID", "guard=FAILURE")


# Held-out corpus: every condition of 3 statuses (then SUCCESS) over three children.
GUARD_CONDITIONS = list(itertools.product("srf", repeat=3))
GUARD_CHILDREN = {
    "counter": ("{tick_counter: {name: child, duration: 2}}",
                lambda: py_trees.behaviours.TickCounter("child", 2, S)),
    "queue": ("{status_queue: {name: child, queue: [running, running, success], eventually: failure}}",
              lambda: queue("child", [R, R, S], F)),
    "running": ("{running: {name: child}}", lambda: py_trees.behaviours.Running(name="child")),
}
LETTER = {"s": S, "r": R, "f": F}


@pytest.mark.parametrize("child", sorted(GUARD_CHILDREN))
def test_eternal_guard_ticks_like_py_trees_eternal_guard_whatever_the_condition(write_tree, child):
    yaml_child, make_child = GUARD_CHILDREN[child]
    for letters in GUARD_CONDITIONS:
        names = [{"s": "success", "r": "running", "f": "failure"}[c] for c in letters]
        loaded = load(write_tree, f"""
            eternal_guard:
              name: guard
              condition: {{status_queue: {{name: c, queue: [{', '.join(names)}], eventually: success}}}}
              child: {yaml_child}
        """)
        # py_trees' own class, its condition a callable returning the same statuses
        condition = queue("c", [LETTER[c] for c in letters])
        hand = py_trees.decorators.EternalGuard(
            "guard", make_child(), condition=lambda q=condition: (q.tick_once(), q.status)[1])
        ours, theirs = [], []
        for _ in range(6):
            loaded.root.tick_once()
            hand.tick_once()
            ours.append(tuple(f"{n.name}={n.status.value}" for n in loaded.root.iterate()
                              if n.name != "c"))
            theirs.append(tuple(f"{n.name}={n.status.value}" for n in hand.iterate()))
        assert ours == theirs, f"condition {letters}, child {child}"


def test_eternal_guard_keeps_ticking_its_child_while_the_condition_runs(write_tree):
    # The held-out case: py_trees succeeds at tick 4; a sequence without
    # memory would restart the child on every RUNNING condition and fail at tick 5.
    loaded = load(write_tree, """
        eternal_guard:
          name: guard
          condition: {status_queue: {name: c, queue: [success, running, running, running], eventually: failure}}
          child: {tick_counter: {name: child, duration: 3}}
    """)
    got = [s[-1] for s in statuses(loaded.root, 5)]
    assert got[:4] == ["guard=RUNNING"] * 3 + ["guard=SUCCESS"]


def test_timeout_lets_the_child_run_exactly_its_seconds(clock_tree):
    summary = run_tree(clock_tree("""
          timeout:
            seconds: 1.0
            child: {primitive: {slot: work, steps: 10, dt: 0.25}}
    """))
    # 0.25 s of work per tick: after tick 4 the child has run exactly 1.0 s, which is
    # not "longer than 1.0 s"; the timeout fires on tick 5.
    assert (summary["status"], summary["ticks"]) == ("failure", 5)
    assert summary["reason"] == "timeout: child ran over 1 s of sim time"


def test_count_and_blackboard_comparisons_tick_like_py_trees(write_tree):
    loaded = load(write_tree, """
        sequence:
          name: root
          memory: false
          children:
            - set_blackboard_variable: {name: set a, key: /a, value: 3}
            - set_blackboard_variable: {name: set b, key: /b, value: 5}
            - count: {name: counted, child: {compare_blackboard_variables: {name: a<b, key1: /a, key2: /b, operator: "<"}}}
            - check_blackboard_variable_values:
                name: both
                logic: and
                checks: [{key: /a, operator: "==", value: 3}, {key: /b, operator: ">", value: 4}]
            - wait_for_blackboard_variable_value: {name: wait b, key: /b, operator: "==", value: 5}
    """)
    hand = py_trees.composites.Sequence("root", memory=False, children=[
        py_trees.behaviours.SetBlackboardVariable("set a", "/a", 3, overwrite=True),
        py_trees.behaviours.SetBlackboardVariable("set b", "/b", 5, overwrite=True),
        py_trees.decorators.Count("counted", child=py_trees.behaviours.CompareBlackboardVariables(
            "a<b", "/a", "/b", operator.lt)),
        py_trees.behaviours.CheckBlackboardVariableValues("both", checks=[
            ComparisonExpression("/a", 3, operator.eq), ComparisonExpression("/b", 4, operator.gt)],
            operator=operator.and_),
        py_trees.behaviours.WaitForBlackboardVariableValue(
            "wait b", ComparisonExpression("/b", 5, operator.eq)),
    ])
    got = statuses(loaded.root, 3)
    py_trees.blackboard.Blackboard.clear()
    assert got == statuses(hand, 3)
    assert got[-1][-1] == "root=SUCCESS"
    counted = next(n for n in loaded.root.iterate() if n.name == "counted")
    assert counted.success_count == 3


def test_either_or_idiom_ticks_like_py_trees(write_tree):
    def joystick(tick):
        py_trees.blackboard.Blackboard.set("/joystick", "one" if tick < 3 else "two")

    loaded = load(write_tree, """
        either_or:
          name: EitherOr
          conditions: [{key: /joystick, value: one}, {key: /joystick, value: two}]
          children: [{tick_counter: {name: Subtree 1, duration: 2}}, {tick_counter: {name: Subtree 2, duration: 2}}]
    """, header="inputs: [/joystick]\n")
    got = statuses(loaded.root, 8, joystick)
    hand = py_trees.idioms.either_or(
        conditions=[ComparisonExpression("/joystick", "one", operator.eq),
                    ComparisonExpression("/joystick", "two", operator.eq)],
        subtrees=[py_trees.behaviours.TickCounter("Subtree 1", 2, S),
                  py_trees.behaviours.TickCounter("Subtree 2", 2, S)], name="EitherOr")
    assert got == statuses(hand, 8, joystick)
    assert any("Subtree 2=RUNNING" in step for step in got)


def test_either_or_needs_one_condition_per_child(write_tree):
    path = write_tree("""
        tree: t
        inputs: [/j]
        root:
          either_or:
            conditions: [{key: /j, value: 1}]
            children: [success, failure]
    """)
    with pytest.raises(Exception) as info:
        load_tree(path)
    assert "5:17: node 'either_or': parameter 'conditions': needs one condition per child" in str(info.value)


def test_oneshot_and_pick_up_where_you_left_off_idioms_tick_like_py_trees(write_tree):
    loaded = load(write_tree, """
        sequence:
          name: root
          memory: false
          children:
            - oneshot: {name: once, key: /done_once, child: {status_queue: {name: q, queue: [running, success], eventually: failure}}}
            - pick_up_where_you_left_off:
                name: chores
                children: [{tick_counter: {name: Wash, duration: 1}}, {tick_counter: {name: Dry, duration: 1}}]
    """)
    got = statuses(loaded.root, 7)
    py_trees.blackboard.Blackboard.clear()
    hand = py_trees.composites.Sequence("root", memory=False, children=[
        py_trees.idioms.oneshot(queue("q", [R, S], F), name="once", variable_name="/done_once"),
        py_trees.idioms.pick_up_where_you_left_off("chores", [
            py_trees.behaviours.TickCounter("Wash", 1, S), py_trees.behaviours.TickCounter("Dry", 1, S)])])
    assert got == statuses(hand, 7)


def test_py_trees_for_each_ticks_its_child_on_an_empty_list_for_each_does_not(write_tree):
    loaded = load(write_tree, """
        sequence:
          name: root
          children:
            - py_trees_for_each: {name: theirs, items: /none, as: /x, child: {count: {name: c1, child: success}}}
            - for_each: {name: ours, items: /none, as: /y, child: {count: {name: c2, child: success}}}
    """, header="blackboard: {/none: []}\n")
    loaded.root.tick_once()
    counts = {n.name: n.total_tick_count for n in loaded.root.iterate() if n.name in ("c1", "c2")}
    assert counts == {"c1": 1, "c2": 0}
    hand = py_trees.decorators.ForEach("theirs", py_trees.decorators.Count("c1", py_trees.behaviours.Success()),
                                       source_key="/none", target_key="/x")
    hand.tick_once()
    assert hand.decorated.total_tick_count == 1
    docs = {name: e.doc for name, e in default_registry().entries("node").items()}
    assert "empty list succeeds without ticking the child" in docs["for_each"]
    assert "empty list still ticks the child" in docs["py_trees_for_each"]


def test_probabilistic_behaviour_is_seeded_by_the_run(write_tree):
    def draws(seed):
        run = RunState(streams=Streams(seed))
        loaded = load(write_tree, "probabilistic_behaviour: {weights: [1, 1, 2]}", run=run)
        out = []
        for _ in range(400):
            loaded.root.tick_once()
            out.append(loaded.root.status)
        return out

    a, b, c = draws(1), draws(1), draws(2)
    assert a == b and a != c
    # weights 1:1:2 -> RUNNING with p = 1/2; 400 draws, 4 sigma: 160..240
    assert 160 <= a.count(R) <= 240
    assert 60 <= a.count(S) <= 140 and 60 <= a.count(F) <= 140


def test_dummy_is_documented_by_what_it_returns():
    docs = {name: e.doc for name, e in default_registry().entries("node").items()}
    assert docs["dummy"].startswith("RUNNING on every tick")
    assert docs["success"].startswith("SUCCESS on every tick")
    assert docs["failure_is_success"].startswith("The child's FAILURE becomes SUCCESS")


def test_status_queue_rejects_a_misspelt_status_with_a_suggestion(write_tree):
    path = write_tree("""
        tree: t
        root:
          status_queue:
            queue:
              - running
              - RUNING
    """)
    with pytest.raises(Exception) as info:
        load_tree(path)
    assert str(info.value) == (
        f"{path}:6:9: node 'status_queue': queue[1] expected one of 'success', 'failure', "
        "'running', 'invalid', got string \"RUNING\" (did you mean 'running'?)")
