"""The command line: exit codes, clean errors (no tracebacks), outputs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from bt_clutter.programs.cli import main

REPO = Path(__file__).resolve().parents[2]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bt_clutter", *args], capture_output=True,
                          text=True, cwd=REPO, timeout=120)


GOOD = """
tree: good
world: clock
primitives: {work: testing.scripted}
root:
  sequence:
    - primitive: {slot: work, steps: 2}
"""


def test_validate_exit_codes_and_positions(write_tree):
    good = write_tree(GOOD, name="good.yaml")
    bad = write_tree("tree: bad\nroot:\n  sequnce: [success]\n", name="bad.yaml")
    result = cli("validate", str(good), str(bad))
    assert result.returncode == 2
    assert f"{bad}:3:3: unknown node type 'sequnce' (did you mean 'sequence'?)" in result.stderr
    assert "Traceback" not in result.stderr
    assert f"{good}: ok" in result.stdout
    assert cli("validate", str(good)).returncode == 0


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
    assert "status    success" in printed and "work_executions" in printed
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
    assert retry["params"]["attempts"]["default"] == "3"


@pytest.mark.parametrize("args", [["run"], ["frobnicate"]])
def test_usage_errors_exit_2(args):
    result = cli(*args)
    assert result.returncode == 2 and "usage:" in result.stderr


def test_sigint_stops_a_run_and_leaves_a_readable_recording(write_tree, tmp_path):
    import signal
    import time

    path = write_tree("""
        tree: forever
        world: clock
        primitives: {work: testing.scripted}
        root: {primitive: {slot: work, steps: 100000000, dt: 0.01}}
    """)
    rrd, out = tmp_path / "run.rrd", tmp_path / "s.json"
    proc = subprocess.Popen([sys.executable, "-m", "bt_clutter", "run", str(path), "--record",
                             str(rrd), "--json", str(out)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    first = proc.stderr.readline()  # the progress line: the tree is ticking
    assert first.startswith("tick"), first
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "status    interrupted" in stdout
    summary = json.loads(out.read_text())
    assert summary["status"] == "interrupted" and summary["metrics"]["halts"] == 1
    verify = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(rrd)],
                            capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
