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
