"""The run loop: guarded nodes, Ctrl-C, determinism, summaries and recordings."""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys

import py_trees
import pytest
from py_trees.common import Status
from tree_text import clock_tree_text

from bt_clutter.nodes.base import Node
from bt_clutter.registry import Registry, register_node
from bt_clutter.runner import run_tree


@register_node("test_explode", doc="Raises on its n-th update (tests only).")
class Explode(Node):
    def update(self) -> Status:
        raise RuntimeError("boom")


@register_node("test_interrupt", doc="Raises KeyboardInterrupt as if the user hit Ctrl-C.")
class Interrupt(Node):
    def update(self) -> Status:
        raise KeyboardInterrupt


SCRIPTED = clock_tree_text("""
sequence:
  - primitive: {slot: work, steps: 3}
  - selector:
      - primitive: {slot: work, steps: 2, fail: empty_grasp}
      - primitive: {slot: work, steps: 1}
""", tree="scripted")


# The installed plugins plus this module's test nodes.
REGISTRY = Registry.from_entry_points()
REGISTRY.add_plugin("tests", __name__)


def test_scripted_run_summary(write_tree, tmp_path):
    out = tmp_path / "summary.json"
    summary = run_tree(write_tree(SCRIPTED), json_path=out)
    assert summary["status"] == "success"
    assert summary["ticks"] == 7  # 3 + 2 + 1 steps, each on its own tick, + the final return
    assert summary["metrics"]["work_executions"] == 3
    assert summary["primitives"]["work"]["failures"] == {"empty_grasp": 1}
    assert summary["sim_time_s"] == pytest.approx(0.6 + 0.05, abs=1e-9)
    assert json.loads(out.read_text())["status"] == "success"


def test_exception_in_node_becomes_failure_with_event(write_tree):
    path = write_tree("""
        tree: t
        world: clock
        root:
          selector:
            - test_explode: {}
            - success: {}
    """)
    summary = run_tree(path, registry=REGISTRY)
    assert summary["status"] == "success"  # the selector fell back past the broken node
    # a success that hid an exception still says what it was, in the summary
    assert summary["errors"] == 1
    assert summary["error_messages"] == ["tick 1, selector/test_explode: RuntimeError in "
                                         "update: boom"]
    from bt_clutter.programs.cli import print_summary

    out = io.StringIO()
    print_summary(summary, file=out)
    assert re.search(r"^error +tick 1, selector/test_explode: RuntimeError in update: boom",
                     out.getvalue(), re.M)


def test_exception_reason_reaches_the_summary(write_tree):
    summary = run_tree(write_tree("""
        tree: t
        world: clock
        root: {test_explode: {}}
    """), registry=REGISTRY)
    assert summary["status"] == "failure"
    assert summary["reason"] == "RuntimeError in update: boom"


@pytest.mark.slow
def test_ctrl_c_halts_running_primitive_and_keeps_recording(clock_tree, tmp_path):
    rrd = tmp_path / "run.rrd"
    out = tmp_path / "s.json"
    path = clock_tree("""
          parallel:
            policy: success_on_all
            children:
              - primitive: {slot: work, steps: 50}
              - sequence:
                  - tick_counter: {duration: 3}
                  - test_interrupt: {}
    """)
    summary = run_tree(path, record=rrd, json_path=out, registry=REGISTRY)
    assert summary["status"] == "interrupted"
    assert summary["metrics"]["halts"] == 1  # the running primitive was told to halt
    assert json.loads(out.read_text())["status"] == "interrupted"
    verify = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(rrd)],
                            capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


def test_same_seed_same_run(write_tree):
    path = write_tree(SCRIPTED)
    a, b = run_tree(path, seed=3), run_tree(path, seed=3)
    for key in ("status", "ticks", "sim_time_s", "metrics"):
        if key == "metrics":
            a[key].pop("wall_time_s"), b[key].pop("wall_time_s")
        assert a[key] == b[key]


def test_max_ticks_ends_an_endless_tree(write_tree):
    summary = run_tree(write_tree("""
        tree: t
        world: clock
        root: running
    """), max_ticks=25)
    assert (summary["status"], summary["ticks"]) == ("max_ticks", 25)


def test_wait_counts_sim_time(write_tree):
    summary = run_tree(write_tree("""
        tree: t
        world: clock
        root: {wait: {seconds: 1.0}}
    """))
    # idle ticks advance the clock by 0.05 s: 1.0 s is reached on tick 21
    assert summary["status"] == "success"
    assert summary["ticks"] == 21


def test_recording_has_tree_events_and_timelines(write_tree, tmp_path):
    from rerun.chunk import RrdReader

    rrd = tmp_path / "run.rrd"
    run_tree(write_tree(SCRIPTED), record=rrd)
    paths, timelines = set(), set()
    for chunk in RrdReader(str(rrd)).stream().to_chunks():
        paths.add(str(chunk.entity_path))
        timelines.update(chunk.timeline_names)
    assert {"/bt/tree", "/bt/events"} <= paths
    assert {"/bt/blackboard", "/blackboard/last_failure", "/world/primitive/plan"} <= paths
    assert {"tick", "sim_time"} <= {str(t) for t in timelines}


def test_blackboard_is_cleared_between_runs(write_tree):
    path = write_tree("""
        tree: t
        world: clock
        root:
          sequence:
            - check_blackboard_variable_exists: {key: /leftover}
    """)
    py_trees.blackboard.Blackboard.set("/leftover", 1)
    with pytest.raises(Exception):  # noqa: B017 - nothing writes /leftover: invalid tree
        run_tree(path)


@register_node("test_bad_setup", doc="Raises in setup (tests only).")
class BadSetup(Node):
    def setup(self, **kwargs) -> None:
        raise RuntimeError("no hardware")

    def update(self) -> Status:
        return Status.SUCCESS


SETUP_REGISTRY = Registry.from_entry_points()
SETUP_REGISTRY.add_plugin("tests", __name__)


def test_setup_failures_are_problems_at_the_node(write_tree):
    from bt_clutter.yamlsrc import SourceFileError

    path = write_tree("""
        tree: t
        world: clock
        root:
          sequence:
            - test_bad_setup: {}
    """)
    with pytest.raises(SourceFileError) as info:
        run_tree(path, registry=SETUP_REGISTRY)
    assert str(info.value) == (f"{path}:5:7: node 'sequence/test_bad_setup' failed its setup: "
                               "RuntimeError: no hardware")


def test_bad_run_options_are_run_errors(write_tree):
    from bt_clutter.runner import RunError

    path = write_tree(SCRIPTED)
    for kwargs in ({"max_ticks": 0}, {"max_ticks": -1}, {"seed": -5}):
        with pytest.raises(RunError):
            run_tree(path, **kwargs)


@register_node("test_slow", doc="Takes 20 ms of wall time per tick (tests only).")
class Slow(Node):
    def update(self) -> Status:
        import time

        time.sleep(0.02)
        return Status.RUNNING


FLUSH_REGISTRY = Registry.from_entry_points()
FLUSH_REGISTRY.add_plugin("tests", __name__)


@pytest.mark.slow
def test_the_recording_is_flushed_at_a_bounded_interval(write_tree, tmp_path, monkeypatch):
    import time

    import bt_clutter.runner as runner
    from bt_clutter.recording import Recorder

    flushes: list[float] = []

    class Counting(Recorder):
        def flush(self) -> None:
            flushes.append(time.monotonic())
            super().flush()

    monkeypatch.setattr(runner, "Recorder", Counting)
    run_tree(write_tree("tree: t\nworld: clock\nroot: test_slow\n"), record=tmp_path / "r.rrd",
             max_ticks=150, registry=FLUSH_REGISTRY)  # about 3 s of wall time
    gaps = [b - a for a, b in zip(flushes, flushes[1:], strict=False)]
    assert len(flushes) >= 3 and max(gaps) < runner.FLUSH_INTERVAL + 0.2, gaps
