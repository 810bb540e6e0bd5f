"""The shelf experiment's jobs and summaries (episodes themselves: tests/trees)."""

from __future__ import annotations

import math

from bt_clutter.experiments.shelf import POLICIES, make_jobs, stop_reason, summarise


def test_jobs_pair_the_policies_on_the_same_scenes():
    jobs = make_jobs([3, 5], [1, 2], scenes=4, policies=POLICIES, seed=7)
    assert len(jobs) == 2 * 2 * 4 * 3
    assert len({j.id for j in jobs}) == len(jobs)
    by_scene: dict[tuple, set] = {}
    for j in jobs:
        key = (j.labels["objects"], j.labels["depth"], j.labels["scene"])
        by_scene.setdefault(key, set()).add(j.scene["seed"])
        assert j.params["planner"] == j.labels["policy"] and j.params["h0"] == 1
    assert all(len(seeds) == 1 for seeds in by_scene.values())  # one scene for every policy
    assert make_jobs([3], [1], 2, ["adaptive"], 7)[0].scene == jobs[0].scene


def test_stop_reasons():
    assert stop_reason({"status": "success", "reason": ""}, 10) == "found"
    assert stop_reason({"status": "failure", "reason": "no progress after 10 iterations"},
                       10) == "move budget spent"
    assert stop_reason({"status": "failure", "reason": "target not here"}, 10) == "target not here"


def test_summary_per_setting():
    def row(policy, found, moves, ms1=100.0, steps1=1):
        return {"policy": policy, "objects": 4, "depth": 1, "found": found, "moves": moves,
                "real_time_factor": 8.0, "planning_ms_h1": ms1, "planning_steps_h1": steps1,
                "planning_ms_h2": 0.0, "planning_steps_h2": 0, "plans_h1": 1, "plans_h2": 0}

    rows = [row("adaptive", 1, 1), row("adaptive", 1, 3, 300.0, 2), row("adaptive", 0, 10),
            row("greedy", 0, 2)]
    s = {d["policy"]: d for d in summarise(rows)}
    assert s["adaptive"]["success"] == 2 / 3
    assert s["adaptive"]["moves_to_find"] == 2.0
    assert s["adaptive"]["ms_per_iteration_h1"] == (100 + 300 + 100) / 4  # all steps, summed
    assert math.isnan(s["adaptive"]["ms_per_iteration_h2"])
    assert math.isnan(s["greedy"]["moves_to_find"])


def test_fetch_jobs_run_the_fetch_tree_on_the_search_scenes():
    import pytest

    search = make_jobs([4], [1, 2], scenes=2, policies=["adaptive"], seed=3)
    fetch = make_jobs([4], [1, 2], scenes=2, policies=["adaptive"], seed=3, task="fetch")
    assert [j.scene for j in fetch] == [j.scene for j in search]  # the same scenes
    assert {j.tree for j in fetch} == {"fetch"} and all(j.id.endswith("-fetch") for j in fetch)
    assert all(j.params == {"max_moves": 10} for j in fetch)  # the fetch tree's own params
    with pytest.raises(ValueError, match="--policies adaptive"):
        make_jobs([4], [1], 1, ["random"], 0, task="fetch")
    with pytest.raises(ValueError, match="task must be one of"):
        make_jobs([4], [1], 1, ["adaptive"], 0, task="bring")


def test_the_fetch_section_counts_of_the_searches_that_saw_the_target():
    from bt_clutter.experiments.shelf import fetch_section

    def row(found, on_tray, fetched, after, dropped=0):
        return {"found": found, "on_tray": on_tray, "fetched": fetched,
                "moves_after_found": after, "dropped": dropped, "knocked_over": 0,
                "clearing_moves_after_found": None if after is None else after - 1}

    rows = [row(1, 1, 1, 1), row(1, 1, 0, 2), row(1, 0, 0, 3, dropped=1), row(0, 0, 0, None)]
    table = fetch_section(rows)[-1].splitlines()[-1]
    assert table == "| 4 | 3 | 2 (66.7 %) | 1 (33.3 %) | 2.00 | 1.00 | 3 (75.0 %) |"
    # Rows of an earlier run (no clearing column) still report.
    old = [{k: v for k, v in r.items() if k != "clearing_moves_after_found"} for r in rows]
    assert fetch_section(old)[-1].splitlines()[-1].startswith("| 4 | 3 |")
