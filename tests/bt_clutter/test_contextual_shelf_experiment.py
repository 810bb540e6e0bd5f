"""`bt-clutter experiment contextual --world shelf`: one scene, two planners, through the engine."""

from __future__ import annotations

import pytest

from bt_clutter.experiments import contextual_shelf as cs
from bt_clutter.experiments.engine import run_sweep


@pytest.mark.slow
def test_every_planner_searches_the_same_scene_and_the_report_pairs_them(tmp_path) -> None:
    jobs = [s.job for s in cs.searches(1, seed=0, planners=("move-only", "contextual-mc"))]
    assert len({j.seed for j in jobs}) == 1  # the same scene (and seed) for both planners
    assert jobs[0].world_params == {"context": "default", "columns": 4, "rows": 2,
                                    "objects": 5, "target_depth": 1,
                                    "depth_noise": "kinect"}  # the experiments' camera
    results = run_sweep(cs.EXPERIMENT, jobs, tmp_path, config={"searches": 1}, progress=False)
    rows = results.rows
    assert [r["planner"] for r in rows] == ["move-only", "contextual-mc"]
    for r in rows:
        assert r["status"] == "success" and r["found"] == 1 and r["found_within_budget"] == 1
        assert r["moves"] == r["relocations"] + r["removals"] + r["replacements"] >= 1
    mc = rows[1]
    assert mc["categorize_actions"] == 1 and mc["categorized_objects"] >= 2
    text = cs.report(results, tmp_path)
    assert "Move-only vs Contextual-MC" in text
    assert (tmp_path / "contextual_shelf.md").is_file() and (tmp_path / "moves.png").is_file()


def test_three_rows_get_a_budget_of_fifteen_and_the_report_splits_by_depth(tmp_path) -> None:
    jobs = cs.searches(2, seed=0, rows=3, objects=8, planners=("move-only", "contextual-mc"),
                       depths=(2, 1))
    assert [(s.depth, s.index, s.planner) for s in jobs[:3]] == [
        (2, 0, "move-only"), (2, 0, "contextual-mc"), (2, 1, "move-only")]
    assert {s.max_moves for s in jobs} == {15} and {s.max_steps for s in jobs} == {45}
    assert len({s.job.id for s in jobs}) == len(jobs)  # depth is part of the id
    assert jobs[0].job.params["max_steps"] == 45
    assert cs.searches(1, seed=0)[0].max_moves == 10  # two rows: the issue-13 budget

    def row(index: int, planner: str, depth: int, moves: int) -> dict:
        return {"index": index, "planner": planner, "columns": 4, "rows": 3, "objects": 8,
                "depth": depth, "categorizer": "shelf", "max_moves": 15, "found": 1,
                "found_within_budget": int(moves <= 15), "moves": moves,
                "categorize_actions": 1, "categorized_objects": 2, "failed_actions": 0,
                "failures": "", "dropped_objects": 0, "lost_objects": 0, "knocked_over": 0}

    rows = [row(k, p, d, m) for d in (1, 2) for k in range(3)
            for p, m in (("move-only", 3 + k + d), ("contextual-mc", 1 + d))]
    rows[-1]["moves"], rows[-1]["found_within_budget"] = 16, 0
    text = cs.report_from_rows(rows, tmp_path)
    assert "## Target depth 1" in text and "## Target depth 2" in text
    assert "Budget: 15 moves." in text and "found within 15" in text
    depth2 = text.split("## Target depth 2")[1]
    assert "| Contextual-MC | 2/3 |" in depth2 and "| Move-only | 3/3 |" in depth2
    assert (tmp_path / "moves.png").is_file()
