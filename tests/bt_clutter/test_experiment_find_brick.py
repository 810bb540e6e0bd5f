"""``bt-clutter experiment find-brick``: jobs on shared scenes, the report, one real scene."""

from __future__ import annotations

import pytest

from bt_clutter.experiments import catalog
from bt_clutter.experiments import find_brick as fb
from bt_clutter.sim.find_scenes import covering


def test_both_trees_run_the_same_scenes_and_most_bury_the_brick(tmp_path):
    jobs = fb.make_jobs(3, 0, "red", "2x4", tmp_path)
    assert [j.labels["approach"] for j in jobs] == ["find", "sort"] * 3
    for find, sort in zip(jobs[::2], jobs[1::2], strict=True):
        assert find.scene == sort.scene and find.seed == sort.seed
        assert find.params == {"color": "red", "size": "2x4", "sort_by": "color"}
    buried = [j.labels["buried"] for j in jobs[::2]]
    assert buried == [1, 1, 0]
    for job in jobs[::2]:
        (k,) = [i for i, b in enumerate(job.scene) if (b.color, b.size) == ("red", "2x4")]
        assert (covering(job.scene, k) > 0) == bool(job.labels["buried"])
    assert len(list((tmp_path / "scenes").glob("*.yaml"))) == 3
    assert catalog.resolve("find-brick") is fb.EXPERIMENT


def row(trial, approach, manipulations, found=1, buried=1, moved=2):
    return {"trial": trial, "approach": approach, "buried": buried, "status": "success",
            "found_and_binned": found, "binned_sensed": found, "manipulations": manipulations,
            "other_bricks_moved": moved, "other_bricks_binned": 0 if approach == "find" else 5,
            "sim_time_s": 30.0}


def test_the_report_gives_rates_within_the_budget_and_a_paired_test(tmp_path):
    rows = [row(0, "find", 2), row(0, "sort", 9), row(1, "find", 7), row(1, "sort", 12),
            row(2, "find", 3, buried=0), row(2, "sort", 8, buried=0),
            row(3, "find", 4, found=0), row(3, "sort", 10)]
    config = {"color": "red", "size": "2x4", "bricks": 12, "density": 857.1, "piled": 4,
              "seed": 0, "depth_noise": "kinect"}
    md = fb.tables(rows, tmp_path, config)
    assert "buried under another brick in 3 of 4 scenes (buried fraction 0.75)" in md
    # find: 3 of 4 found; within 6 manipulations: scenes 0 and 2 only (1 took 7, 3 failed)
    assert "| find | all | 4 | 75.0 % | 50.0 % | 4.00 ± 2.16 |" in md
    assert "| sort | all | 4 | 100.0 % | 0.0 % |" in md
    t = fb.paired(rows, "manipulations")
    assert t.n == 4 and t.mean_a == 4.0 and t.mean_b == 9.75 and t.pvalue < 0.01
    assert (tmp_path / "manipulations.png").exists()


@pytest.mark.sim
@pytest.mark.slow
def test_one_scene_runs_both_trees(tmp_path):
    jobs = fb.make_jobs(1, 0, "red", "2x4", tmp_path)
    rows = {j.labels["approach"]: fb.episode(j) for j in jobs}
    for r in rows.values():
        assert r["status"] == "success", r["reason"]
        assert r["found_and_binned"] in (0, 1) and r["manipulations"] >= 1
        assert r["described_bricks"] == 1
    assert rows["find"]["other_bricks_binned"] == 0
