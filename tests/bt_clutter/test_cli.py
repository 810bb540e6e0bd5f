"""The command line: exit codes, clean errors (no tracebacks), outputs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from tree_text import clock_tree_text

from bt_clutter.programs.cli import main

REPO = Path(__file__).resolve().parents[2]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bt_clutter", *args], capture_output=True,
                          text=True, cwd=REPO, timeout=120)


GOOD = clock_tree_text("""
sequence:
  - primitive: {slot: work, steps: 2}
""", tree="good")


@pytest.mark.slow
def test_validate_exit_codes_and_positions(write_tree):
    good = write_tree(GOOD, name="good.yaml")
    bad = write_tree("tree: bad\nroot:\n  sequnce: [success]\n", name="bad.yaml")
    result = cli("validate", str(good), str(bad))
    assert result.returncode == 2
    assert f"{bad}:3:3: unknown node type 'sequnce' (did you mean 'sequence'?)" in result.stderr
    assert "Traceback" not in result.stderr
    assert f"{good}: ok" in result.stdout
    assert cli("validate", str(good)).returncode == 0


@pytest.mark.slow
def test_run_invalid_tree_is_clean(write_tree):
    bad = write_tree("tree: bad\nroot: [\n")
    result = cli("run", str(bad))
    assert result.returncode == 2
    assert result.stderr.startswith(f"{bad}:")
    assert "Traceback" not in result.stderr


def test_run_prints_summary_and_writes_json(write_tree, tmp_path, capsys):
    out = tmp_path / "s.json"
    code = main(["run", str(write_tree(GOOD)), "--json", str(out), "--quiet"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "status    success: sequence succeeded" in printed and "work_executions" in printed
    assert json.loads(out.read_text())["metrics"]["work_executions"] == 1


def test_primitive_override_rebinds_a_slot(write_tree, tmp_path, capsys):
    out = tmp_path / "s.json"
    code = main(["run", str(write_tree(GOOD)), "--quiet", "--json", str(out),
                 "--primitive", "work=bt_clutter.testing:ScriptedPrimitive"])
    assert code == 0
    bad = main(["run", str(write_tree(GOOD)), "--quiet", "--primitive", "work=nowhere:Thing"])
    assert bad == 2
    assert "<command line>:1:1: cannot import primitive 'nowhere:Thing'" in capsys.readouterr().err


def test_param_override_and_failure_exit_code(write_tree, capsys):
    path = write_tree("""
        tree: t
        world: clock
        params: {outcome: success}
        root: {status_queue: {queue: [$outcome]}}
    """)
    assert main(["run", str(path), "--quiet"]) == 0
    assert main(["run", str(path), "--quiet", "--param", "outcome=failure"]) == 1


def test_render_terminal_and_dot(write_tree, tmp_path, capsys):
    path = write_tree(GOOD)
    assert main(["render", str(path)]) == 0
    assert "work" in capsys.readouterr().out  # a primitive node is named by its slot
    dot = tmp_path / "t.dot"
    assert main(["render", str(path), "-o", str(dot)]) == 0
    assert dot.read_text().startswith("digraph")


def test_nodes_lists_everything_with_params(capsys):
    assert main(["nodes", "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    names = {(r["kind"], r["name"]) for r in records}
    assert {("node", "sequence"), ("node", "primitive"), ("node", "timeout"),
            ("primitive", "testing.scripted"), ("world", "clock")} <= names
    retry = next(r for r in records if r["name"] == "retry")
    assert retry["params"]["attempts"]["default"] == 3


@pytest.mark.slow
@pytest.mark.parametrize("args", [["run"], ["frobnicate"]])
def test_usage_errors_exit_2(args):
    result = cli(*args)
    assert result.returncode == 2 and "usage:" in result.stderr


# ---------------------------------------------------------------- issue 8

FOREVER = """
tree: forever
world: clock
primitives: {work: testing.scripted}
root: {primitive: {slot: work, steps: 100000000, dt: 0.01}}
"""


def no_traceback(result: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in result.stderr + result.stdout, result.stderr


@pytest.mark.slow
@pytest.mark.parametrize(("args", "message"), [
    (["--seed", "-5"], "argument --seed: expected a non-negative integer, got -5"),
    (["--max-ticks", "-1"], "argument --max-ticks: expected a positive number of ticks, got -1"),
    (["--max-ticks", "0"], "argument --max-ticks: expected a positive number of ticks, got 0"),
])
def test_bad_numbers_are_usage_errors(write_tree, args, message):
    result = cli("run", str(write_tree(GOOD)), *args)
    assert result.returncode == 2 and message in result.stderr
    no_traceback(result)


@pytest.mark.slow
def test_bad_output_paths_are_reported_before_the_run(write_tree, tmp_path):
    tree = str(write_tree(GOOD))
    for option, path, why in [("--json", "/proc/x.json", "cannot write there"),
                              ("--json", str(tmp_path), "is a directory"),
                              ("--record", "/proc/x.rrd", "cannot write there"),
                              ("--record", str(tmp_path), "is a directory")]:
        result = cli("run", tree, "--quiet", option, path)
        assert result.returncode == 2, (option, path, result.stderr)
        assert result.stderr.startswith(f"error: {option} {path}: {why}")
        assert result.stdout == ""  # nothing ran
        no_traceback(result)
    result = cli("render", tree, "-o", "/proc/x.dot")
    assert result.returncode == 2 and "error: -o /proc/x.dot: cannot write there" in result.stderr


@pytest.mark.slow
def test_world_params_are_checked_before_the_run(write_tree):
    grid = write_tree("""
        tree: g
        world: {type: grid, rows: 3, cols: 3}
        root: success
    """)
    result = cli("run", str(grid), "--world-param", "rows=40")
    assert result.returncode == 2
    assert "<command line>:1:1: --world-param rows: world 'grid': parameter 'rows' must be at " \
           "most 16, got 40" in result.stderr
    no_traceback(result)
    crowded = write_tree("tree: g\nworld: {type: grid, rows: 3, cols: 3, objects: 20}\nroot: success\n",
                         name="crowded.yaml")
    result = cli("validate", str(crowded))
    assert result.returncode == 2 and "cannot place 20 objects in a 3x3 grid" in result.stderr


@pytest.mark.slow
def test_primitive_modules_that_fail_to_import_are_problems(write_tree, tmp_path):
    (tmp_path / "broken_syntax_prims.py").write_text("def oops(:\n")
    (tmp_path / "raising_prims.py").write_text("raise RuntimeError('no robot here')\n")
    tree = str(write_tree(GOOD))
    for spec, expected in [
        ("work=broken_syntax_prims:X", "cannot import primitive 'broken_syntax_prims:X': syntax "
                                       "error in its module at"),
        ("work=raising_prims:X", "cannot import primitive 'raising_prims:X': importing its "
                                 "module raised RuntimeError: no robot here"),
    ]:
        result = subprocess.run([sys.executable, "-m", "bt_clutter", "run", tree, "--primitive",
                                 spec], capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert result.returncode == 2 and expected in result.stderr, result.stderr
        no_traceback(result)


@pytest.mark.slow
def test_typos_in_overrides_are_errors(write_tree):
    tree = str(write_tree("""
        tree: t
        world: clock
        primitives: {spread: testing.scripted}
        params: {h0: 2}
        root: {primitive: {slot: spread}}
    """))
    for args, expected in [
        (["--primitive", "spred=testing.scripted"],
         "the tree has no primitive slot 'spred' (did you mean 'spread'?)"),
        (["--primitive", "=testing.scripted"], "expected SLOT=IMPLEMENTATION"),
        (["--param", "unknown=1"], "--param unknown: tree.yaml has no parameter 'unknown'"),
        (["--param", "h0=abc"], "parameter 'h0' expected an integer, got string \"abc\""),
        (["--param", "h0=2.5"], "parameter 'h0' expected an integer, got number 2.5"),
    ]:
        result = cli("run", tree, "--quiet", *args)
        assert result.returncode == 2 and expected in result.stderr, (args, result.stderr)
    assert cli("run", tree, "--quiet", "--param", "h0=3").returncode == 0


@pytest.mark.slow
def test_nodes_into_a_closed_pipe_is_quiet():
    # Like `bt-clutter nodes | head -1`, with the reader gone before anything is written.
    proc = subprocess.Popen([sys.executable, "-m", "bt_clutter", "nodes"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert proc.returncode == 0


def test_nodes_json_has_json_values_and_plugins(capsys):
    assert main(["nodes", "--json"]) == 0
    text = capsys.readouterr().out
    records = {(r["kind"], r["name"]): r for r in json.loads(text)}
    one_shot = records[("node", "one_shot")]["params"]["policy"]
    assert one_shot["default"] == "on_completion" and one_shot["required"] is False
    items = records[("node", "for_each")]["params"]["items"]
    assert items["required"] is True and "default" not in items
    assert records[("node", "sequence")]["params"]["memory"]["default"] is True
    assert records[("world", "grid")]["params"]["rows"]["maximum"] == 16
    assert "000000" not in text and "99999" not in text  # no float noise
    assert all(r["plugin"] for r in records.values())
    assert records[("node", "sequence")]["plugin"] == "core"


@pytest.mark.slow
def test_validate_counts_problems_and_checks_scene_and_grid_files(write_tree):
    bad = write_tree("tree: bad\nroot:\n  sequence: [succes, falure]\n", name="bad.yaml")
    scene = write_tree("bricks:\n  - {size: 2x2, color: red, x: 0.5, y: 0.0}\n", name="s.yaml")
    bad_scene = write_tree("bricks:\n  - {size: 2x3, color: red, x: 0.5, y: 0.0}\n",
                           name="bad_scene.yaml")
    grid = write_tree("rows: 3\ncols: 4\nobjects: [[0, 0], [1, 2]]\n", name="g.yaml")
    result = cli("validate", str(bad), str(scene), str(bad_scene), str(grid))
    assert result.returncode == 2
    assert f"{scene}: ok (tabletop scene file 's', 1 brick)" in result.stdout
    assert f"{grid}: ok (grid file 'grid', 3x4, 2 objects)" in result.stdout
    assert f"{bad_scene}:2:12: unknown brick size '2x3'" in result.stderr
    assert result.stderr.rstrip().endswith("3 problems found")


@pytest.mark.slow
def test_small_ones(write_tree, monkeypatch, capsys):
    # --help without RST backticks; the exit statuses and .pdf documented
    help_text = cli("--help").stdout + cli("render", "--help").stdout
    assert "``" not in help_text and "`" not in help_text
    assert "3 an error outside any node" in help_text and ".pdf" in help_text
    # "1 node", not "1 nodes"
    one = write_tree("tree: one\nroot: success\n", name="one.yaml")
    assert "ok (1 node, tree 'one')" in cli("validate", str(one)).stdout
    # render shows the tree's doc
    documented = write_tree("tree: d\ndoc: Picks everything up.\nroot: success\n", name="d.yaml")
    assert "Picks everything up." in cli("render", str(documented)).stdout
    # --gui without a display says so
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["run", str(write_tree(GOOD)), "--quiet", "--gui"]) == 0
    assert "warning: --gui needs a display" in capsys.readouterr().err


@pytest.mark.slow
def test_parallel_with_unmatched_selected_is_exit_2_not_a_traceback(write_tree):
    tree = write_tree("""
        tree: p
        world: clock
        root:
          parallel:
            policy: success_on_selected
            selected: [nobody]
            children: [success, running]
    """)
    for command in ("validate", "run"):
        result = cli(command, str(tree))
        assert result.returncode == 2 and "no child named 'nobody'" in result.stderr
        no_traceback(result)


@pytest.mark.slow
def test_render_dot_quotes_ids_and_parses(tmp_path):
    import pydot

    from bt_clutter.loader import load_tree

    out = tmp_path / "sort.dot"
    assert main(["render", "sort_thesis", "-o", str(out)]) == 0
    graph = pydot.graph_from_dot_data(out.read_text())[0]
    nodes = [n for n in graph.get_nodes() if n.get_name() not in ("node", "graph", "edge")]
    labels = [n.get_label().strip('"').split("\\n")[0] for n in nodes]
    assert len(nodes) == load_tree("sort_thesis").node_count == len(graph.get_edges()) + 1
    assert labels.count("observe:tabletop") == 2
    assert {"region_is:cluttered", "region_is:piled"} <= set(labels)
    assert "manipulation-aided sorting, as published" in graph.get_label()


def test_summary_says_what_ran_and_how(clock_tree, tmp_path, capsys):
    out = tmp_path / "s.json"
    path = clock_tree("""
          repeat_until:
            max: 5
            condition: {check_blackboard_variable_exists: {key: last_outcome}}
            child:
              selector:
                - primitive: {slot: work, fail: empty_grasp}
                - primitive: {slot: work}
    """)
    assert main(["run", str(path), "--quiet", "--json", str(out),
                 "--primitive", "work=bt_clutter.testing:ScriptedPrimitive"]) == 0
    printed = capsys.readouterr().out
    summary = json.loads(out.read_text())
    assert summary["bindings"] == {"work": "bt_clutter.testing:ScriptedPrimitive"}
    assert summary["reason"] == "check_blackboard_variable_exists after 1 iteration"
    assert summary["errors"] == 0
    assert summary["primitives"]["work"]["failures"] == {"empty_grasp": 1}
    assert summary["primitives"]["work"]["implementation"] == "bt_clutter.testing:ScriptedPrimitive"
    assert "bindings  work=bt_clutter.testing:ScriptedPrimitive" in printed
    assert "status    success: check_blackboard_variable_exists after 1 iteration" in printed
    assert "0 errors" in printed
    row = next(line for line in printed.splitlines() if line.strip().startswith("work "))
    assert row.split() == ["work", "bt_clutter.testing:ScriptedPrimitive", "2", "1",
                           "empty_grasp", "1"]


@pytest.mark.slow
def test_grid_summary_names_its_grid_and_progress_shows_cells(tmp_path):
    grid = tmp_path / "g.yaml"
    grid.write_text("name: corner\nrows: 2\ncols: 2\nobjects: [[0, 0]]\n")
    result = cli("run", "explore", "--scene", str(grid), "--json", str(tmp_path / "s.json"))
    assert result.returncode == 0, result.stderr
    assert json.loads((tmp_path / "s.json").read_text())["scene"] == "corner"
    assert "world     grid (scene corner), seed 0" in result.stdout
    first = result.stderr.splitlines()[0]
    assert first.startswith("tick") and "cells known" in first, first


def run_until_ticking(path, *extra):
    proc = subprocess.Popen([sys.executable, "-m", "bt_clutter", "run", str(path), *extra],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    first = proc.stderr.readline()  # the progress line: the tree is ticking
    assert first.startswith("tick"), first
    return proc


@pytest.mark.slow
@pytest.mark.parametrize(("signame", "code", "reason"), [
    ("SIGINT", 130, "interrupted by the user (Ctrl-C)"),
    ("SIGTERM", 143, "terminated by SIGTERM"),
])
def test_a_signal_stops_a_run_and_leaves_summary_and_recording(write_tree, tmp_path, signame,
                                                                code, reason):
    import signal
    import time

    rrd, out = tmp_path / "run.rrd", tmp_path / "s.json"
    proc = run_until_ticking(write_tree(FOREVER), "--record", str(rrd), "--json", str(out))
    time.sleep(0.5)
    proc.send_signal(getattr(signal, signame))
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == code
    assert f"status    interrupted: {reason}" in stdout
    summary = json.loads(out.read_text())
    assert summary["status"] == "interrupted" and summary["reason"] == reason
    assert summary["metrics"]["halts"] == 1  # the running primitive was halted
    verify = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(rrd)],
                            capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


@pytest.mark.slow
def test_a_killed_recording_loses_at_most_the_flush_interval_and_is_recovered(write_tree,
                                                                              tmp_path):
    import signal
    import time

    from rerun.chunk import RrdReader

    from bt_clutter.runner import FLUSH_INTERVAL

    rrd, fixed = tmp_path / "run.rrd", tmp_path / "fixed.rrd"
    proc = run_until_ticking(write_tree(FOREVER), "--record", str(rrd))
    # Wall clock on purpose: the flush interval is wall time. The run lasts 7 intervals; a
    # recording flushed only at the end would lose all of it, one flushed on time at most one
    # interval, plus a second's slack for a loaded machine descheduling the run.
    time.sleep(6 * FLUSH_INTERVAL + 1.0)
    killed_at = time.time()
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    verify = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(rrd)],
                            capture_output=True, text=True)
    assert verify.returncode != 0  # no footer: the writer never finished
    optimize = subprocess.run([sys.executable, "-m", "rerun", "rrd", "optimize", str(rrd), "-o",
                               str(fixed)], capture_output=True, text=True)
    assert optimize.returncode == 0, optimize.stderr
    assert subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(fixed)],
                          capture_output=True).returncode == 0
    logged = [int(ns) / 1e9 for chunk in RrdReader(str(fixed)).stream().to_chunks()
              if str(chunk.entity_path) == "/bt/tree"
              for ns in chunk.to_record_batch().column("log_time").to_numpy().astype("int64")]
    assert logged, "the tree snapshots up to the last flush survived"
    lost = killed_at - max(logged)
    assert lost < 2 * FLUSH_INTERVAL + 1.0, f"{lost:.2f} s of the run lost"
