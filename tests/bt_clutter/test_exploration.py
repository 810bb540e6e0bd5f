"""Exploration: the direct loop, the YAML tree on the same seeds, search, experiments."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from bt_clutter.experiments import exploration as exp
from bt_clutter.experiments.exploration import explore_episode
from bt_clutter.runner import run_tree
from bt_clutter.sim.grid_file import GridSpec
from bt_clutter.sim.grid_world import GridWorld, make_grid

ROOT = Path(__file__).resolve().parents[2]
TREE = ROOT / "trees" / "explore.yaml"


def test_episode_explores_and_every_plan_has_gain() -> None:
    w = make_grid(None, 2, rows=3, cols=4, objects=6)
    r = explore_episode(w, "adaptive", 2)
    assert r.status == "explored" and r.explored and r.unknown_cells == 0
    assert r.actions == w.metrics()["actions"] == len(r.moves) > 0
    assert r.iterations == len(r.horizons) and all(h >= 2 for h in r.horizons)
    assert w.clock.now == pytest.approx(r.actions * 1.0)


def test_stuck_episode_ends_with_no_valid_moves() -> None:
    w = GridWorld(GridSpec(2, 2, ((0, 0), (0, 1))))  # full front row
    r = explore_episode(w, "adaptive", 1)
    assert r.status == "incomplete: no valid moves" and r.actions == 0 and r.unknown_cells == 2


def test_fixed_horizon_stops_without_gain() -> None:
    # column 0: object in front of a known object hiding one cell; horizon 1 has no gain
    w = GridWorld(GridSpec(3, 2, ((0, 0), (1, 0))))
    fixed = explore_episode(w, "fixed", 1)
    assert fixed.status == "incomplete: no information gain" and fixed.unknown_cells == 1
    adaptive = explore_episode(GridWorld(GridSpec(3, 2, ((0, 0), (1, 0)))), "adaptive", 1)
    assert adaptive.explored and adaptive.horizons[0] == 1 and max(adaptive.horizons) > 1


def test_random_baseline_is_seeded() -> None:
    runs = [explore_episode(make_grid(None, 4, rows=3, cols=4, objects=5), "random", 2,
                            rng=np.random.default_rng(9)) for _ in range(2)]
    assert runs[0].moves == runs[1].moves and runs[0].explored


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_tree_gives_the_same_actions_as_the_direct_loop(seed: int) -> None:
    summary = run_tree(TREE, seed=seed)
    direct = explore_episode(make_grid(None, seed, rows=3, cols=4, objects=6, target=True),
                             "adaptive", 2)
    assert summary["status"] == "success"
    assert summary["metrics"]["actions"] == direct.actions
    assert summary["metrics"]["explored"] is True


def test_tree_stuck_fails_with_no_valid_moves() -> None:
    # seed 1 with 8 objects fills the front row: nothing can move
    direct = explore_episode(make_grid(None, 1, rows=3, cols=4, objects=8, target=True))
    assert direct.status == "incomplete: no valid moves"
    summary = run_tree(TREE, seed=1, world_params={"objects": 8})
    assert summary["status"] == "failure" and summary["reason"] == "no valid moves"


def test_tree_fixed_baseline_stops_with_no_information_gain() -> None:
    summary = run_tree(TREE, seed=0, params={"planner": "fixed", "h0": 1})
    direct = explore_episode(make_grid(None, 0, rows=3, cols=4, objects=6, target=True), "fixed", 1)
    assert summary["reason"] == direct.stop_reason == "no information gain"
    assert summary["metrics"]["actions"] == direct.actions


def test_search_stops_when_the_target_is_seen() -> None:
    scene = ROOT / "trees" / "grids" / "search_4x4.yaml"
    summary = run_tree(TREE, scene=str(scene), params={"stop_when": "target", "h0": 1})
    assert summary["status"] == "success" and summary["metrics"]["target_found"] is True
    explore = run_tree(TREE, scene=str(scene), params={"h0": 1})
    assert explore["metrics"]["actions"] >= summary["metrics"]["actions"]


def test_experiment_writes_csv_markdown_and_figures(tmp_path: Path) -> None:
    ap = argparse.ArgumentParser()
    exp.add_arguments(ap)
    for fig in ("3.5", "3.7"):
        args = ap.parse_args(["--figure", fig, "--placements", "3", "--out", str(tmp_path),
                              "--no-progress"])
        assert exp.main(args) == 0
    md = (tmp_path / "exploration.md").read_text()
    assert "Fig. 3.7" in md and "Thesis" in md
    assert (tmp_path / "fig3_7.png").stat().st_size > 0
    rows = (tmp_path / "fig3_5.csv").read_text().splitlines()
    assert len(rows) == 1 + 8  # header + 2..9 objects


def test_parallel_rows_equal_serial_rows() -> None:
    tasks = exp.figure_tasks("3.4", seed=1, placements=2)
    serial = exp.run_tasks(tasks, workers=1, progress=False)
    parallel = exp.run_tasks(tasks, workers=2, progress=False)
    drop = ("planning_ms",)
    assert [{k: v for k, v in r.items() if k not in drop} for r in serial] == \
        [{k: v for k, v in r.items() if k not in drop} for r in parallel]
