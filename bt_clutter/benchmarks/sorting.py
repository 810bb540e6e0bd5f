"""Benchmark: real-time factor of a sorting episode (target: at least 5x real time).

Runs ``trees/sort.yaml`` on a generated 18-brick scene at 857.1 bricks/m² in
pybullet DIRECT mode on one BLAS thread and prints simulated seconds, wall
seconds and their ratio, with the share of wall time spent in perception.

    bt-clutter bench sorting [--seed 0] [--density 857.1] [--bricks 18]
"""

from __future__ import annotations

import argparse
import time

from bt_clutter.benchmarks.single_core import reexec_single_core


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--density", type=float, default=857.1)
    parser.add_argument("--bricks", type=int, default=18)
    parser.add_argument("--tree", default="sort", help="tree file or shipped tree name")
    parser.add_argument("--max-ticks", type=int, default=20000)


def main(args: argparse.Namespace) -> int:
    code = reexec_single_core(["bench", "sorting", "--seed", str(args.seed), "--density",
                               str(args.density), "--bricks", str(args.bricks), "--tree", args.tree,
                               "--max-ticks", str(args.max_ticks)])
    if code is not None:
        return code
    from bt_clutter.runner import run_tree
    from bt_clutter.sim.scenes import generate_scene

    scene = generate_scene(n_bricks=args.bricks, density=args.density, seed=args.seed)
    spent = {"perception": 0.0}
    from dataclasses import replace

    from bt_clutter.registry import Registry

    # Time perception by wrapping the registered pipeline, in a registry of this run's own.
    registry = Registry.from_entry_points()
    entry = registry.get("perception", "tabletop")
    assert entry is not None
    pipeline = entry.target

    def timed(*a, **k):
        start = time.perf_counter()
        try:
            return pipeline(*a, **k)
        finally:
            spent["perception"] += time.perf_counter() - start

    registry.replace(replace(entry, target=timed))
    summary = run_tree(args.tree, scene=scene, seed=args.seed, max_ticks=args.max_ticks,
                       registry=registry)
    sim, wall = summary["sim_time_s"], summary["wall_time_s"]
    m = summary["metrics"]
    print(f"{args.bricks} bricks at {args.density} bricks/m^2 (seed {args.seed}), {args.tree}")
    print(f"  status {summary['status']}: {summary['reason'] or 'table clear'}")
    print(f"  sorted {m.get('sorted_correctly')}/{m.get('objects')}, "
          f"{m.get('manipulations')} manipulations, {summary['ticks']} ticks")
    print(f"  simulated {sim:.1f} s in {wall:.1f} s wall: {sim / wall:.1f}x real time "
          f"(target >= 5x); perception pipeline (render excluded) "
          f"{spent['perception'] / wall:.0%} of wall time")
    return 0
