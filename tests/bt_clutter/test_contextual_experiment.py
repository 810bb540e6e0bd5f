"""experiment contextual: pure seeded jobs, rows -> tables and figures, CLI."""

from __future__ import annotations

import argparse
from pathlib import Path

from bt_clutter.experiments import contextual as exp

VOLATILE = ("wall_ms", "planning_ms", "max_decision_ms", "decision_ms")


def stable(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in VOLATILE}


def test_jobs_pair_planners_on_the_same_worlds() -> None:
    jobs = exp.thesis_jobs(6, seed=0)
    assert len(jobs) == 24
    by_planner = {p: [j.world_seed for j in jobs if j.planner == p] for p in exp.PLANNERS}
    assert len({tuple(v) for v in by_planner.values()}) == 1
    assert sorted({(j.objects, j.depth) for j in jobs if j.planner == "random"}) == [
        (14, 1), (14, 2), (15, 1), (15, 2), (16, 1), (16, 2)]
    assert {j.planner_context for j in exp.prior_jobs(3, 0)} == {"swapped"}


def test_run_job_is_a_pure_function_of_the_job() -> None:
    job = exp.Job(1, "contextual-sc", objects=14, depth=2)
    a, b = exp.run_job(job), exp.run_job(job)
    assert stable(a) == stable(b)
    assert a["found"] == 1 and a["status"] == "success" and a["moves"] >= 2
    assert a["categorize_actions"] >= 1 and a["planner_context"] == "default"


def test_parallel_rows_equal_serial_rows() -> None:
    jobs = exp.thesis_jobs(2, seed=3)
    serial = exp.run_jobs(jobs, workers=1, progress=False)
    parallel = exp.run_jobs(jobs, workers=2, progress=False)
    assert [stable(r) for r in serial] == [stable(r) for r in parallel]


def test_experiment_writes_csv_markdown_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "ctx"
    args = argparse.Namespace(study="prior", searches=3, prior_searches=3, scaling_searches=1,
                              categorizer="oracle", workers=1, seed=0, out=str(out),
                              report_only=False, no_progress=True)
    assert exp.main(args) == 0
    for name in ("searches.csv", "contextual.md", "fig4_6.png", "fig4_7.png", "prior.png"):
        assert (out / name).is_file(), name
    text = (out / "contextual.md").read_text()
    assert "Table 4.1" in text and "Wrong prior" in text and "/ 7e-05" in text
    rows = exp.read_rows(out / "searches.csv")
    assert len(rows) == 3 * 4 + 3 * 2
    again = exp.report_from_rows(rows, tmp_path / "again")
    assert again.split("## Table 4.1")[1] == text.split("## Table 4.1")[1]


def test_table_4_1_pairs_by_world() -> None:
    rows = [{"study": "thesis", "index": i, "planner": p, "depth": 1, "objects": 14,
             "moves": m} for i in range(4)
            for p, m in (("random", 9 + i), ("move-only", 5 + i), ("contextual-sc", 3 + i % 2),
                         ("contextual-mc", 2 + i % 2))]
    t = {d["pair"]: d for d in exp.table_4_1(rows)}
    assert t["Move-only & Contextual-SC"]["all_diff"] < 0
    assert t["Move-only & Contextual-SC"]["depth1_p"] is not None
    assert t["Contextual-SC & Contextual-MC"]["all_diff"] == -1.0
