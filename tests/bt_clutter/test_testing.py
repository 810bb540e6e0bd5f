"""bt_clutter.testing: scripted outcome sequences, testing.run's result, the bt_tree fixture."""

from __future__ import annotations

import re

import pytest

from bt_clutter import testing
from bt_clutter.testing import Status
from bt_clutter.yamlsrc import SourceFileError

R, S, F, INV = Status.RUNNING, Status.SUCCESS, Status.FAILURE, Status.INVALID


def clock(root: str, slots: str = "grasp", extra: str = "") -> str:
    """A clock-world tree with the scripted primitive bound to each of ``slots``."""
    bound = ", ".join(f"{s}: testing.scripted" for s in slots.split())
    body = "\n".join("  " + line for line in root.strip("\n").splitlines())
    return f"tree: t\nworld: clock\nprimitives: {{{bound}}}\n{extra}root:\n{body}\n"


RETRY = clock("""
retry:
  name: grasp until done
  attempts: 5
  child:
    primitive: {name: grasp, slot: grasp, outcomes: [failure, failure, success]}
""")


def test_outcomes_are_played_one_per_execution_in_order():
    result = testing.run(RETRY)
    assert result.status == "success"
    assert [(c.outcome, c.reason, c.started, c.tick) for c in result.calls] == [
        ("failure", "error", 1, 2), ("failure", "error", 3, 4), ("success", None, 5, 6)]
    assert result.statuses("grasp") == [R, F, R, F, R, S]
    assert result.statuses("grasp until done") == [R] * 5 + [S]
    assert result.primitives["grasp"]["failures"] == {"error": 2}
    assert result.calls[0].message == "error: scripted outcome 1 of 3"


def test_the_last_outcome_repeats_and_fail_is_the_default_reason():
    result = testing.run(clock("""
repeat:
  successes: 4
  child: {primitive: {slot: grasp, fail: blocked, outcomes: [success, failure]}}
"""))
    assert result.status == "failure"
    assert [(c.outcome, c.reason) for c in result.calls] == [
        ("success", None), ("failure", "blocked")]
    result = testing.run(clock("""
retry:
  attempts: 4
  child: {primitive: {slot: grasp, outcomes: [empty_grasp, failure]}}
"""))
    assert [c.reason for c in result.calls] == ["empty_grasp", "error", "error", "error"]
    assert result.reason == "error: scripted outcome 2 of 2"


def test_each_node_plays_its_own_list_though_they_share_a_slot():
    result = testing.run(clock("""
sequence:
  children:
    - retry:
        attempts: 3
        child: {primitive: {name: first, slot: grasp, outcomes: [empty_grasp, success]}}
    - retry:
        attempts: 3
        child: {primitive: {name: second, slot: grasp, outcomes: [unreachable, success]}}
"""))
    assert result.status == "success"
    assert [(c.node.rsplit("/", 1)[-1], c.outcome, c.reason) for c in result.calls] == [
        ("first", "failure", "empty_grasp"), ("first", "success", None),
        ("second", "failure", "unreachable"), ("second", "success", None)]


def test_steps_and_durations_are_simulated_time():
    # duration alone: ticks of dt (0.1), the last shorter; with steps: equal ticks.
    result = testing.run(clock("""
sequence:
  children:
    - primitive: {name: a, slot: grasp, outcomes: [{duration: 0.25}]}
    - primitive: {name: b, slot: grasp, outcomes: [{steps: 4, duration: 2.0}]}
    - primitive: {name: c, slot: grasp, dt: 0.5, outcomes: [{status: failure, reason: timeout, steps: 2}]}
"""))
    assert result.status == "failure"
    assert result.statuses("a")[:4] == [R, R, R, S]
    assert result.statuses("b")[3:9] == [R, R, R, R, S, S]
    # 0.25 + 2.0 + 1.0 of execution, plus one idle tick (0.05 s): the last, in which no
    # primitive moved (on the others, the next primitive started and took its first step).
    assert result.summary["sim_time_s"] == pytest.approx(0.25 + 2.0 + 1.0 + 0.05)
    assert result.calls[-1][:5] == ("grasp", "testing.scripted", None, "failure", "timeout")


def test_a_failure_in_plan_ends_on_the_tick_it_starts():
    result = testing.run(clock("""
retry:
  attempts: 2
  child: {primitive: {slot: grasp, outcomes: [{reason: no_target, in_plan: true}, {steps: 0}]}}
"""))
    assert result.status == "success"
    assert [(c.outcome, c.reason, c.started, c.tick) for c in result.calls] == [
        ("failure", "no_target", 1, 1), ("success", None, 2, 2)]
    assert result.primitives["grasp"]["plan_failures"] == 1
    assert result.primitives["grasp"]["executions"] == 1


def test_a_running_outcome_runs_until_a_timeout_halts_it():
    result = testing.run(clock("""
selector:
  children:
    - timeout:
        name: at most 1 s
        seconds: 1.0
        child: {primitive: {name: stuck, slot: grasp, dt: 0.25, outcomes: [running]}}
    - primitive: {name: fallback, slot: push, steps: 1}
""", "grasp push"))
    assert result.status == "success"
    assert [(c.slot, c.outcome) for c in result.calls] == [("grasp", "halted"),
                                                          ("push", "success")]
    assert result.summary["metrics"]["halts"] == 1
    stuck = result.statuses("stuck")
    assert stuck[:4] == [R] * 4 and stuck[4] == INV  # 1.25 s > 1.0 s on the fifth tick


def test_the_target_a_node_read_is_in_its_call():
    result = testing.run(clock("""
primitive: {slot: grasp, target: goal, outcomes: [success]}
""", extra="blackboard: {goal: {name: cup, cell: [2, 3]}}\n"))
    assert result.calls[0].target == {"name": "cup", "cell": [2, 3]}


def test_bad_outcomes_are_reported_at_the_entry():
    with pytest.raises(SourceFileError) as caught:
        testing.run(clock("""
sequence:
  children:
    - primitive: {slot: grasp, outcomes: [failure, sucess, {reason: emtpy_grasp}]}
    - primitive:
        slot: grasp
        outcomes:
          - {stpes: 2}
          - {status: success, reason: blocked}
          - {status: running, duration: 1}
          - {steps: -1}
"""))
    found = [(p.line, p.col, p.message) for p in caught.value.problems]
    lines = {(line, col): message for line, col, message in found}
    assert len(found) == 6, found
    assert "outcomes[1]" in lines[(7, 54)] and "did you mean 'success'?" in lines[(7, 54)]
    assert "outcomes[2] reason" in lines[(7, 62)] and "'empty_grasp'" in lines[(7, 62)]
    assert "has no key 'stpes' (did you mean 'steps'?)" in lines[(11, 15)]
    assert "'reason' and 'in_plan' are for status failure, not success" in lines[(12, 15)]
    assert "a running outcome never ends" in lines[(13, 15)]
    assert "steps expected a whole number of ticks >= 0" in lines[(14, 15)]


def test_outcomes_must_be_a_list():
    with pytest.raises(SourceFileError, match=r"tree.yaml:5:38: .*'outcomes' expected a list"):
        testing.run(clock("primitive: {slot: grasp, outcomes: success}"))


def test_node_names_resolve_to_one_path():
    result = testing.run(clock("""
sequence:
  name: both
  children:
    - sequence: {name: left, children: [{primitive: {name: grasp, slot: grasp}}]}
    - sequence: {name: right, children: [{primitive: {name: grasp, slot: grasp}}]}
"""))
    assert result.nodes == ["both", "both/left", "both/left/grasp", "both/right",
                            "both/right/grasp"]
    assert result.node("left/grasp") == "both/left/grasp"
    assert result.statuses("both/right/grasp") == [INV, R, S]
    with pytest.raises(LookupError, match=re.escape("'grasp' names 2 nodes: both/left/grasp, "
                                                    "both/right/grasp")):
        result.statuses("grasp")
    with pytest.raises(LookupError, match=r"no node 'lefft' \(did you mean 'left'\?\)"):
        result.statuses("lefft")
    assert [c.node for c in result.calls_of("grasp")] == ["both/left/grasp",
                                                         "both/right/grasp"]
    assert [c.node for c in result.calls_of("right/grasp")] == ["both/right/grasp"]


def test_a_file_and_its_overrides(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text(clock("primitive: {slot: grasp, fail: $why}", extra="params: {why: null}\n"))
    assert testing.run(path).status == "success"
    result = testing.run(str(path), params={"why": "slipped"}, max_ticks=1)
    assert (result.status, result.ticks, result.calls) == ("max_ticks", 1, [])
    result = testing.run(path, params={"why": "slipped"})
    assert result.reason == "slipped: scripted failure"
    written = testing.run(clock("primitive: {slot: grasp}"), folder=tmp_path, name="x.yaml")
    assert written.summary["tree_file"] == str(tmp_path / "x.yaml")


def test_on_tick_sees_the_run_and_may_interrupt_it():
    from bt_clutter.runner import Interrupted

    seen = []

    def stop(tick, loaded):
        seen.append(tick)
        if tick == 3:
            raise Interrupted("enough")

    result = testing.run(clock("primitive: {slot: grasp, steps: 10}"), on_tick=stop)
    assert (result.status, result.reason, seen) == ("interrupted", "enough", [1, 2, 3])
    assert [(c.outcome, c.tick) for c in result.calls] == [("halted", 3)]
    assert result.statuses("grasp") == [R, R, R]


def test_the_fixture_writes_and_runs_a_tree(bt_tree):
    bt_tree.write("""
        from bt_clutter.testing import ScriptedPrimitive


        class Slow(ScriptedPrimitive):
            pass
    """, "my_doubles.py")
    result = bt_tree(RETRY, primitives={"grasp": "my_doubles:Slow"})
    assert result.status == "success"
    assert result.calls[0].primitive == "my_doubles:Slow"
    assert (bt_tree.folder / "tree.yaml").read_text() == RETRY


def test_the_project_fixtures_still_work_beside_the_plugin(clock_tree, bt_tree):
    path = clock_tree("primitive: {slot: work, outcomes: [blocked]}")
    assert bt_tree(name=path.name).calls[0].reason == "blocked"
