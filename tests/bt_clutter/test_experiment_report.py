"""Results pages: written from a results file alone, stating where its rows came from."""

from __future__ import annotations

import json
from pathlib import Path

from bt_clutter.experiments.backends import InlineBackend
from bt_clutter.experiments.engine import Experiment, Job, run_sweep
from bt_clutter.experiments.report import MARKER, write_page
from bt_clutter.programs.cli import main as cli


def square(job: Job) -> dict:
    return {"value": job.seed * job.seed}


def squares_report(results, out_dir: Path) -> str:
    (out_dir / "plot.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    total = sum(r["value"] for r in results.rows)
    return f"# Squares\n\n| total |\n|---|\n| {total} |\n\n![plot](plot.png)\n"


SQUARES = Experiment("squares", episode=square, report=squares_report)


def sweep(out: Path, **kwargs) -> None:
    run_sweep(SQUARES, [Job(f"j{i}", seed=i) for i in range(4)], out, config={"n": 4},
              backend=InlineBackend(), progress=False, **kwargs)


def test_the_page_states_command_commit_machine_and_date(tmp_path):
    sweep(tmp_path / "data", command="bt-clutter experiment squares --n 4")
    page = write_page(tmp_path / "data", tmp_path / "docs" / "squares.md",
                      generated_by="bt-clutter experiment report data --markdown squares.md")
    text = page.read_text()
    assert text.startswith(MARKER + "\n# Results: squares\n")
    assert "| command | `bt-clutter experiment squares --n 4` |" in text
    assert "| commit | `" in text and "| machine | " in text and " cores, load average" in text
    assert "| date | 20" in text and " UTC |" in text
    assert "| rows | 4 of 4 jobs (0 failed) |" in text
    assert "## Squares" in text and "| 14 |" in text  # the report's own, one level down
    assert "![plot](squares/plot.png)" in text
    assert (tmp_path / "docs" / "squares" / "plot.png").exists()
    assert "[../data/results.jsonl](../data/results.jsonl)" in text


def test_resumed_sweeps_keep_every_invocation(tmp_path):
    sweep(tmp_path, command="first")
    sweep(tmp_path, command="second", resume=True)
    header = json.loads((tmp_path / "results.jsonl").read_text().splitlines()[0])
    assert [r["command"] for r in header["runs"]] == ["first", "second"]
    assert header["runs"][0]["jobs_run"] == 4 and header["runs"][1]["jobs_run"] == 0
    assert {"commit", "cores", "load_start", "load_end", "started", "finished",
            "packages"} <= set(header["runs"][1])


def test_a_file_written_before_run_records_still_reports(tmp_path, capsys):
    sweep(tmp_path / "data")
    path = tmp_path / "data" / "results.jsonl"
    lines = path.read_text().splitlines()
    header = json.loads(lines[0])
    del header["runs"]
    path.write_text("\n".join([json.dumps(header), *lines[1:]]) + "\n")
    assert cli(["experiment", "report", str(tmp_path / "data"), "--markdown",
                str(tmp_path / "page.md")]) == 0
    assert "not recorded" in (tmp_path / "page.md").read_text()


def test_a_page_named_after_its_results_folder_keeps_the_results(tmp_path):
    """``report out --markdown out.md``: the figures' folder would be ``out`` itself, so
    they go to ``out-figures`` and the results file stays."""
    sweep(tmp_path / "out")
    (tmp_path / "out" / "notes.txt").write_text("mine")
    page = write_page(tmp_path / "out", tmp_path / "out.md", generated_by="report")
    assert (tmp_path / "out" / "results.jsonl").exists()
    assert (tmp_path / "out" / "notes.txt").read_text() == "mine"
    assert (tmp_path / "out-figures" / "plot.png").exists()
    assert "![plot](out-figures/plot.png)" in page.read_text()
    # a page rewritten keeps its folder's other files, replacing only its figures
    docs = tmp_path / "docs"
    write_page(tmp_path / "out", docs / "squares.md", generated_by="report")
    (docs / "squares" / "keep.txt").write_text("mine")
    (docs / "squares" / "stale.png").write_bytes(b"old")
    write_page(tmp_path / "out", docs / "squares.md", generated_by="report")
    assert (docs / "squares" / "keep.txt").exists() and not (docs / "squares" / "stale.png").exists()
