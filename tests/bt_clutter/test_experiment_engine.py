"""The experiment engine on a fast stand-in episode: results file, resume, errors, backends."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bt_clutter.experiments import engine
from bt_clutter.experiments.backends import (
    BackendError,
    InlineBackend,
    LocalBackend,
    make_backend,
)
from bt_clutter.experiments.engine import Experiment, Job, SweepError, comparable, run_sweep
from bt_clutter.experiments.progress import SweepProgress, format_duration
from bt_clutter.experiments.results import ResultsError, load
from bt_clutter.programs.cli import main as cli

CALLS: list[str] = []  # jobs the inline backend ran in this process


def toy_episode(job: Job) -> dict[str, Any]:
    """Seeded and cheap; misbehaves on request (labels) to exercise the engine."""
    CALLS.append(job.id)
    how = job.params.get("fail")
    if how == "raise":
        raise RuntimeError(f"broken job {job.id}")
    if how == "die":
        os._exit(3)  # a worker killed by a native crash
    if how == "interrupt":
        return {"status": "interrupted"}
    rng = np.random.default_rng(job.seed)
    return {"status": "success", "draw": float(rng.random()), "count": np.int64(job.seed),
            "pair": (1, 2), "undefined": float("nan")}


def toy_report(results: engine.Results, out_dir: Path) -> str:
    total = sum(r.get("count", 0) for r in results.rows if r["status"] != "error")
    (out_dir / "report.md").write_text(f"total {total}\n")
    return f"total {total} over {len(results.rows)} rows, {len(results.missing)} missing"


TOY = Experiment("toy", episode=toy_episode, report=toy_report)


def jobs(n: int = 6, **fail: str) -> list[Job]:
    return [Job(f"j{i}", seed=i, params={"fail": fail.get(f"j{i}")}, labels={"i": i})
            for i in range(n)]


def sweep(out: Path, job_list: list[Job], **kwargs: Any) -> engine.Results:
    kwargs.setdefault("backend", InlineBackend())
    kwargs.setdefault("config", {"n": len(job_list)})
    return run_sweep(TOY, job_list, out, progress=False, **kwargs)


def lines(path: Path) -> list[dict[str, Any]]:
    return [json.loads(x) for x in path.read_text().splitlines()]


def test_rows_are_written_per_job_in_job_order_with_plain_values(tmp_path: Path) -> None:
    results = sweep(tmp_path, jobs(3))
    header, *rows = lines(tmp_path / "results.jsonl")
    assert header["experiment"] == "toy" and header["jobs"] == ["j0", "j1", "j2"]
    assert header["report"] == f"{__name__}:toy_report" and header["config"] == {"n": 3}
    assert [r["job"] for r in rows] == ["j0", "j1", "j2"] == [r["job"] for r in results.rows]
    first = rows[0]
    assert list(first)[:3] == ["job", "i", "status"]
    assert first["pair"] == [1, 2] and first["undefined"] is None and first["count"] == 0
    assert first["error"] == "" and first["wall_time_s"] >= 0
    assert first["draw"] == float(np.random.default_rng(0).random())
    assert results.rows == load(tmp_path).rows  # what is returned is what the file says


def test_a_raising_job_is_an_error_row_and_resume_runs_only_what_is_left(tmp_path: Path) -> None:
    CALLS.clear()
    first = sweep(tmp_path, jobs(4, j1="raise"))
    assert [r["status"] for r in first.rows] == ["success", "error", "success", "success"]
    assert first.rows[1]["error"] == "RuntimeError: broken job j1"
    assert "toy_episode" in first.rows[1]["traceback"]
    CALLS.clear()
    again = sweep(tmp_path, jobs(4), resume=True)  # the fault is gone: j1 runs again
    assert CALLS == ["j1"]
    assert [r["status"] for r in again.rows] == ["success"] * 4
    assert again.rows[0] == first.rows[0]  # kept as written, not rerun
    assert len(lines(tmp_path / "results.jsonl")) == 5  # compacted: header + one row per job


def test_resume_after_a_torn_last_line(tmp_path: Path) -> None:
    reference = sweep(tmp_path / "ref", jobs(4))
    path = tmp_path / "crash" / "results.jsonl"
    sweep(path.parent, jobs(4))
    text = path.read_text().splitlines(keepends=True)
    path.write_text("".join(text[:3]) + text[3][:25])  # two rows, a third cut mid-write
    assert [r["job"] for r in load(path).rows] == ["j0", "j1"]
    assert load(path).missing == ["j2", "j3"]
    CALLS.clear()
    resumed = sweep(path.parent, jobs(4), resume=True)
    assert CALLS == ["j2", "j3"]
    assert comparable(resumed.rows, TOY.wall_clock) == comparable(reference.rows, TOY.wall_clock)


def test_resume_refuses_other_options_and_other_experiments(tmp_path: Path) -> None:
    sweep(tmp_path, jobs(2))
    with pytest.raises(SweepError, match=r"other options \(n: 2 then, 3 now\)"):
        sweep(tmp_path, jobs(3), resume=True)
    other = Experiment("other", episode=toy_episode, report=toy_report)
    with pytest.raises(SweepError, match="holds the 'toy' experiment"):
        run_sweep(other, jobs(2), tmp_path, config={"n": 2}, backend=InlineBackend(),
                  resume=True, progress=False)
    with pytest.raises(SweepError, match="unique; repeated: j0"):
        sweep(tmp_path / "dup", jobs(2) + jobs(1))


def test_interrupted_episodes_are_not_recorded(tmp_path: Path) -> None:
    results = sweep(tmp_path, jobs(3, j1="interrupt"))
    assert [r["job"] for r in results.rows] == ["j0", "j2"]
    assert load(tmp_path).missing == ["j1"]


def test_ctrl_c_keeps_the_rows_written(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    def stop_at_j2(job: Job) -> dict[str, Any]:
        if job.id == "j2":
            raise KeyboardInterrupt
        return toy_episode(job)

    stopping = Experiment("toy", episode=stop_at_j2, report=toy_report)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(stopping, jobs(4), tmp_path, config={"n": 4}, backend=InlineBackend(),
                  progress=False)
    assert [r["job"] for r in load(tmp_path).rows] == ["j0", "j1"]
    assert "stopped: 2 of 4 jobs recorded" in capsys.readouterr().err


@pytest.mark.slow
def test_local_workers_give_the_inline_rows_and_survive_a_dying_worker(tmp_path: Path) -> None:
    inline = sweep(tmp_path / "inline", jobs(6))
    local = sweep(tmp_path / "local", jobs(6), backend=LocalBackend(2))
    assert comparable(local.rows, TOY.wall_clock) == comparable(inline.rows, TOY.wall_clock)
    broken = sweep(tmp_path / "broken", jobs(6, j0="die"), backend=LocalBackend(1))
    statuses = {r["job"]: r["status"] for r in broken.rows}
    assert statuses["j0"] == "error" and "worker process died" in broken.rows[0]["error"]
    # the sweep went on in a new pool: every job has a row, the late ones succeeded
    assert set(statuses) == {f"j{i}" for i in range(6)} and statuses["j5"] == "success"


def test_report_redraws_from_the_results_file(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    sweep(tmp_path, jobs(3))
    assert not (tmp_path / "report.md").exists()  # the sweep runs; reports are separate
    assert cli(["experiment", "report", str(tmp_path)]) == 0
    out = capsys.readouterr()
    assert "total 3 over 3 rows, 0 missing" in out.out and "3 of 3 jobs" in out.err
    assert (tmp_path / "report.md").read_text() == "total 3\n"
    assert cli(["experiment", "report", str(tmp_path / "nothing")]) == 2
    assert "no results file" in capsys.readouterr().err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "results.jsonl").write_text('{"job": 1}\n')
    with pytest.raises(ResultsError, match=r"results.jsonl:1:1: not a bt-clutter results file"):
        load(tmp_path / "bad")


def test_backend_options_are_checked() -> None:
    with pytest.raises(BackendError, match="--address needs --backend ray"):
        make_backend("local", 2, "auto")
    with pytest.raises(BackendError, match="at least 1"):
        make_backend("local", 0)
    assert make_backend("local", 2).workers == 2


def test_progress_counts_done_failed_remaining_rate_and_eta() -> None:
    ticks = iter([0.0, 0.0, 60.0, 120.0])
    out = io.StringIO()
    with SweepProgress(10, "sorting runs", done=4, stream=out, clock=lambda: next(ticks)) as bar:
        bar.advance(failed=True)  # resumed jobs count as done, not towards the rate
        bar.advance()
    assert out.getvalue().splitlines() == [
        "sorting runs: 4/10 done, 0 failed, 6 remaining, ? episodes/min, ETA ?",
        "sorting runs: 5/10 done, 1 failed, 5 remaining, 1.0 episodes/min, ETA 5m00s",
        "sorting runs: 6/10 done, 1 failed, 4 remaining, 1.0 episodes/min, ETA 4m00s"]
    assert format_duration(3725) == "1h02m" and format_duration(float("nan")) == "?"
