"""experiment contextual: seeded searches on the engine, rows -> tables and figures."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from bt_clutter.experiments import contextual as exp
from bt_clutter.experiments.backends import InlineBackend, LocalBackend
from bt_clutter.experiments.contextual_report import pomcp_section, pomcp_table, table_4_1
from bt_clutter.experiments.engine import comparable, redraw


def test_searches_pair_planners_on_the_same_worlds() -> None:
    searches = exp.thesis_searches(6, seed=0)
    assert len(searches) == 6 * len(exp.DEFAULT_PLANNERS)
    by_planner = {p: [s.world_seed for s in searches if s.planner == p]
                  for p in exp.DEFAULT_PLANNERS}
    assert len({tuple(v) for v in by_planner.values()}) == 1
    assert sorted({(s.objects, s.depth) for s in searches if s.planner == "random"}) == [
        (14, 1), (14, 2), (15, 1), (15, 2), (16, 1), (16, 2)]
    assert {s.planner_context for s in exp.prior_searches(3, 0)} == {"swapped"}
    jobs = [s.job for s in searches + exp.prior_searches(6, 0)]
    assert len({j.id for j in jobs}) == len(jobs)


@pytest.mark.slow
def test_episode_is_a_pure_function_of_the_job() -> None:
    job = exp.Search(1, "contextual-sc", objects=14, depth=2).job
    a, b = exp.episode(job), exp.episode(job)
    drop = exp.EXPERIMENT.wall_clock
    assert comparable([a], drop) == comparable([b], drop)
    assert a["found"] == 1 and a["status"] == "success" and a["moves"] >= 2
    assert a["categorize_actions"] >= 1


@pytest.mark.slow
def test_rows_in_this_process_equal_worker_rows(tmp_path: Path) -> None:
    searches = exp.thesis_searches(2, seed=3)
    here = exp.run_searches(searches, tmp_path / "a", backend=InlineBackend(), progress=False)
    workers = exp.run_searches(searches, tmp_path / "b", backend=LocalBackend(2),
                               progress=False)
    assert comparable(here, exp.EXPERIMENT.wall_clock) == \
        comparable(workers, exp.EXPERIMENT.wall_clock)


@pytest.mark.slow
def test_experiment_writes_results_markdown_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "ctx"
    ap = argparse.ArgumentParser()
    exp.add_arguments(ap)
    args = ap.parse_args(["--study", "prior", "--searches", "2", "--prior-searches", "2",
                          "--out", str(out), "--no-progress"])
    assert exp.main(args) == 0
    for name in ("results.jsonl", "searches.csv", "contextual.md", "fig4_6.png", "fig4_7.png",
                 "prior.png"):
        assert (out / name).is_file(), name
    text = (out / "contextual.md").read_text()
    assert "Table 4.1" in text and "Wrong prior" in text and "/ 7e-05" in text
    _, again = redraw(out)
    assert again.split("## Table 4.1")[1] == text.split("## Table 4.1")[1]


def test_table_4_1_pairs_by_world() -> None:
    rows = [{"study": "thesis", "index": i, "planner": p, "depth": 1, "objects": 14,
             "moves": m} for i in range(4)
            for p, m in (("random", 9 + i), ("move-only", 5 + i), ("contextual-sc", 3 + i % 2),
                         ("contextual-mc", 2 + i % 2))]
    t = {d["pair"]: d for d in table_4_1(rows)}
    assert t["Move-only & Contextual-SC"]["all_diff"] < 0
    assert t["Move-only & Contextual-SC"]["depth1_p"] is not None
    assert t["Contextual-SC & Contextual-MC"]["all_diff"] == -1.0


def test_categorizer_seconds_come_from_the_categorizer_model() -> None:
    from bt_clutter.primitives.categorize import CategorizeCloud, CategorizeOracle, median_minutes
    from bt_clutter.tasks.contextual import categorizer_seconds

    assert categorizer_seconds(CategorizeOracle()) == 0.0
    one = categorizer_seconds(CategorizeCloud())
    assert one > 60.0 * median_minutes(0.06)  # the slowest of 3 workers
    assert categorizer_seconds(CategorizeCloud(), objects=5) > one
    assert categorizer_seconds(None) == 0.0


def test_pomcp_rows_run_the_pomcp_planner_at_their_budget() -> None:
    """pomcp-10x is the pomcp planner with ten times the simulations, on the same worlds
    (the first N with a limit); the report pairs each POMCP row with contextual-MC."""
    searches = exp.thesis_searches(4, seed=0, planners=("contextual-mc", "pomcp", "pomcp-10x"),
                                   pomcp_simulations=30, pomcp_10x_searches=2)
    jobs = {(s.index, s.planner): s.job for s in searches}
    assert jobs[(0, "pomcp")].params["planner"] == "pomcp"
    assert jobs[(0, "pomcp")].params["pomcp_simulations"] == 30
    assert jobs[(1, "pomcp-10x")].params["pomcp_simulations"] == 300
    assert (2, "pomcp-10x") not in jobs and (3, "pomcp") in jobs
    assert jobs[(0, "pomcp")].scene == jobs[(0, "contextual-mc")].scene
    rows = [{"study": "thesis", "index": i, "planner": p, "depth": 1 + i % 3, "objects": 14,
             "moves": m, "found": 1, "decision_ms": 100.0, "max_decision_ms": 200.0,
             "categorize_actions": 1, "categorized_objects": 3, "pomcp_simulations": 30}
            for i in range(4) for p, m in (("contextual-mc", 3 + i % 2), ("pomcp", 5 + i % 3))]
    t = pomcp_table(rows)[0]
    assert t["planner"] == "pomcp" and t["n"] == 4 and t["diff"] == 2.25
    assert t["moves"] == 5.75 and t["reference_moves"] == 3.5 and t["p"] is not None
    assert "POMCP (pomdp-py) vs Contextual-MC" in "\n".join(pomcp_section(rows))
