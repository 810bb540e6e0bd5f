"""Benchmark of the exploration planner against the issue's two speed targets.

Prints figures (it is not a timed test):

1. full adaptive exploration (H0 = 2) of a 3x4 grid with 6 objects — total
   planning time per episode (target: at most 30 ms; thesis: 1.4 s in MATLAB);
2. one plan at H = 3 on a 4x4 grid with 8 objects, from the first view of a
   random placement (target: under 200 ms).

    bt-clutter bench planner --episodes 200
"""

from __future__ import annotations

import argparse
import statistics
import time

from bt_clutter.experiments.exploration import Task, episode_summary
from bt_clutter.perception.grid import grid_perception
from bt_clutter.planners.exploration import best_plan
from bt_clutter.sim.grid_world import make_grid


def _summary(name: str, values: list[float], target: float) -> str:
    ms = sorted(v * 1000 for v in values)
    p95 = ms[min(len(ms) - 1, int(0.95 * len(ms)))]
    verdict = "OK" if ms[-1] <= target * 1000 else "OVER"
    return (f"{name}: mean {statistics.fmean(ms):.2f} ms, median {statistics.median(ms):.2f} ms, "
            f"p95 {p95:.2f} ms, max {ms[-1]:.2f} ms over {len(ms)} runs "
            f"(target <= {target * 1000:.0f} ms: {verdict})")


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--episodes", type=int, default=200, help="placements per figure")
    ap.add_argument("--seed", type=int, default=0)


def main(args: argparse.Namespace) -> int:

    full: list[float] = []
    actions: list[int] = []
    for i in range(args.episodes):
        m = episode_summary(Task(3, 4, 6, i, "adaptive", 2, args.seed).job)["metrics"]
        full.append(m.get("planning_ms", 0.0) / 1000.0)
        actions.append(m["actions"])
    print(_summary("3x4 grid, 6 objects, full exploration at H0=2 (planning time)", full, 0.030))
    print(f"  mean actions {statistics.fmean(actions):.2f}")

    single: list[float] = []
    states: list[int] = []
    for i in range(args.episodes):
        world = make_grid(None, args.seed + i, rows=4, cols=4, objects=8)
        k = grid_perception(world.observe(), None).knowledge()
        t0 = time.perf_counter()
        r = best_plan(k, 3)
        single.append(time.perf_counter() - t0)
        states.append(r.states)
    print(_summary("4x4 grid, 8 objects, one plan at H=3", single, 0.200))
    print(f"  mean search states {statistics.fmean(states):.0f}, max {max(states)}")
    return 0

