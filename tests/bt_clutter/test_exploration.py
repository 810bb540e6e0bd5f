"""Exploration: the YAML tree against a direct Algorithm 1 loop, search, experiments."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from bt_clutter.experiments import exploration as exp
from bt_clutter.experiments.backends import InlineBackend, LocalBackend
from bt_clutter.experiments.engine import comparable
from bt_clutter.loader import load_tree
from bt_clutter.perception.grid import grid_perception
from bt_clutter.planners.exploration import plan, plan_adaptive
from bt_clutter.primitives._search import GridActionParams
from bt_clutter.primitives.grid_relocate import GridRelocate
from bt_clutter.runner import run_tree
from bt_clutter.seeds import Streams
from bt_clutter.shipped import scene_path, tree_path
from bt_clutter.sim.grid_file import GridSpec
from bt_clutter.sim.grid_world import GridWorld, generate_grid

TREE = tree_path("explore")


def direct_loop(world: GridWorld, planner: str = "adaptive", h0: int = 2,
                rng: np.random.Generator | None = None) -> tuple[int, str]:
    """Algorithm 1 written out without a tree (the oracle): (actions, stop reason)."""
    belief = grid_perception(world.observe(), None)
    actions = 0
    while not belief.explored:
        k = belief.knowledge()
        step = (plan_adaptive(k, h0, max_horizon=exp.MAX_HORIZON) if planner == "adaptive"
                else plan(planner, k, h0, rng))
        if step.exhausted:
            return actions, "no valid moves"
        if planner == "fixed" and step.gain == 0:
            return actions, "no information gain"
        for src, dst in step.moves:
            for _ in GridRelocate().execute(world.robot, GridRelocate().plan(belief, [list(src), list(dst)], GridActionParams())):
                pass
            actions += 1
            belief = grid_perception(world.observe(), belief)
    return actions, "explored"


def _grid(seed: int, objects: int = 6, target: bool = True) -> GridSpec:
    return generate_grid(3, 4, objects, seed, target=target)


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_tree_gives_the_same_actions_as_the_direct_loop(seed: int) -> None:
    summary = run_tree(TREE, seed=seed)
    actions, why = direct_loop(GridWorld(_grid(seed)))
    assert summary["status"] == "success" and why == "explored"
    assert summary["metrics"]["actions"] == actions
    assert summary["metrics"]["explored"] is True
    assert summary["metrics"]["plans"] >= 1 and summary["metrics"]["planning_ms"] > 0


def test_tree_stuck_fails_with_no_valid_moves() -> None:
    # seed 1 with 8 objects fills the front row: nothing can move
    assert direct_loop(GridWorld(_grid(1, 8))) == (0, "no valid moves")
    summary = run_tree(TREE, seed=1, world_params={"objects": 8})
    assert summary["status"] == "failure" and summary["reason"] == "no valid moves"


def test_fixed_horizon_stops_without_gain_where_adaptive_goes_on() -> None:
    # column 0: an object in front of a known object hiding one cell; H = 1 has no gain
    grid = GridSpec(3, 2, ((0, 0), (1, 0)))
    fixed = run_tree(TREE, scene=grid, params={"planner": "fixed", "h0": 1})
    assert fixed["reason"] == "no information gain" and fixed["metrics"]["unknown_cells"] == 1
    adaptive = run_tree(TREE, scene=grid, params={"h0": 1})
    assert adaptive["status"] == "success" and adaptive["metrics"]["plans_h1"] == 1
    assert any(adaptive["metrics"].get(f"plans_h{h}") for h in range(2, 6))


def test_random_baseline_is_seeded_and_executes_plans_without_gain() -> None:
    task = exp.Task(3, 4, 5, 0, "random", 2, 9)
    a, b = exp.run_task(task), exp.run_task(task)
    assert comparable([a], exp.EXPERIMENT.wall_clock) == comparable([b], exp.EXPERIMENT.wall_clock)
    assert a["explored"] == 1 and a["actions"] >= 2
    # the tree's random planner runs exactly as the direct loop drawing from the planner
    # node's own stream of the run's seed (bt_clutter.seeds: named by the node's path)
    loaded = load_tree(tree_path("explore"))
    (path,) = [loaded.paths[id(n)] for n in loaded.root.iterate()
               if loaded.info[id(n)].type == "plan_exploration"]
    actions, _ = direct_loop(GridWorld(generate_grid(3, 4, 5, task.world_seed)), "random", 2,
                             Streams(task.planner_seed).node(path))
    assert a["actions"] == actions


def test_search_stops_when_the_target_is_seen() -> None:
    scene = scene_path("search_4x4")
    summary = run_tree(TREE, scene=str(scene), params={"stop_when": "target", "h0": 1})
    assert summary["status"] == "success" and summary["metrics"]["target_found"] is True
    explore = run_tree(TREE, scene=str(scene), params={"h0": 1})
    assert explore["metrics"]["actions"] >= summary["metrics"]["actions"]


@pytest.mark.slow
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


@pytest.mark.slow
def test_rows_in_this_process_equal_worker_rows(tmp_path: Path) -> None:
    tasks = exp.figure_tasks("3.4", seed=1, placements=2)
    here = exp.run_tasks(tasks, tmp_path / "a", backend=InlineBackend(), progress=False)
    workers = exp.run_tasks(tasks, tmp_path / "b", backend=LocalBackend(2), progress=False)
    assert comparable(here, exp.EXPERIMENT.wall_clock) == \
        comparable(workers, exp.EXPERIMENT.wall_clock)


@pytest.mark.slow
def test_thesis_reading_runs_exact_plans_observed_at_their_end(tmp_path: Path) -> None:
    # Fig. 3.4's literal reading: plans of exactly H0 moves, so actions grow with H0.
    ap = argparse.ArgumentParser()
    exp.add_arguments(ap)
    args = ap.parse_args(["--figure", "3.4", "--placements", "2", "--out", str(tmp_path),
                          "--no-progress", "--thesis"])
    assert exp.main(args) == 0
    md = (tmp_path / "exploration.md").read_text()
    assert "literal reading" in md
    rows = exp.run_tasks(exp.figure_tasks("3.4", 0, 2, "thesis"), tmp_path / "rows",
                         backend=InlineBackend(), progress=False)
    assert all(r["reading"] == "thesis" and r["explored"] for r in rows)
    by_h0 = {h: [r["actions"] for r in rows if r["h0"] == h] for h in (1, 4)}
    assert min(by_h0[4]) >= 4 > 0 < min(by_h0[1])


def test_stuck_with_moves_left_is_no_informative_moves() -> None:
    # One column: the object in the middle can only move forward in its own column,
    # which reveals nothing behind it: a valid move, but never an informative one.
    grid = GridSpec(3, 1, ((1, 0),))
    summary = run_tree(TREE, scene=grid, params={"h0": 1, "max_horizon": 4})
    assert summary["status"] == "failure"
    assert summary["reason"] == "no informative moves"
    assert summary["metrics"]["actions"] == 0
