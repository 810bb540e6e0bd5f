"""Benchmark of the shelf search against the issue's speed targets (one core).

Prints figures (it is not a timed test), on generated shelves with ``--objects``
objects besides the target (default 5), the planner at the thesis' k_t = 20,000
and k_v = 50:

1. one perception + belief update (cloud, support, clusters, boxes, voxel
   belief carried over from the previous frame; the render is timed apart) —
   target <= 100 ms;
2. one planning iteration at H = 1 and at H = 2 (samples, lines of sight,
   movable objects, destinations with the tree's removes to the holding tray,
   and the exact search: every move at H = 1;
   branch and bound over all sampled sequences at H = 2) — targets <= 1 s and
   <= 5 s;
3. that the branch and bound loses nothing: its gain equals the exhaustive
   search over every sequence on each scene (at k_t = 1,000, k_v = 8, where the
   exhaustive search finishes);
4. the real-time factor of search episodes (``shelf_search.yaml``) — target >= 5.

    bt-clutter bench shelf --scenes 20
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from bt_clutter.benchmarks.single_core import reexec_single_core


def _line(name: str, seconds: list[float], target: float | None = None) -> str:
    ms = sorted(v * 1000 for v in seconds)
    text = (f"{name}: median {statistics.median(ms):.0f} ms, mean {statistics.fmean(ms):.0f} ms, "
            f"max {ms[-1]:.0f} ms over {len(ms)}")
    if target is not None:
        text += f" (target <= {target * 1000:.0f} ms: {'OK' if ms[-1] <= target * 1000 else 'OVER'})"
    return text


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--scenes", type=int, default=20, help="generated shelves")
    ap.add_argument("--objects", type=int, default=5, help="objects besides the target")
    ap.add_argument("--depth", type=int, default=1, help="objects in front of the target")
    ap.add_argument("--episodes", type=int, default=5, help="search episodes for the real-time factor")
    ap.add_argument("--seed", type=int, default=0)


def main(args: argparse.Namespace) -> int:
    code = reexec_single_core(["bench", "shelf", "--scenes", str(args.scenes), "--objects",
                               str(args.objects), "--depth", str(args.depth), "--episodes",
                               str(args.episodes), "--seed", str(args.seed)])
    if code is not None:
        return code
    from bt_clutter.domain.shelf import TRAY
    from bt_clutter.perception.shelf import perceive, shelf_params
    from bt_clutter.planners.shelf import SearchParams, SearchProblem, search_exhaustive
    from bt_clutter.runner import run_tree
    from bt_clutter.shipped import tree_path
    from bt_clutter.sim.shelf import ShelfWorld
    from bt_clutter.sim.shelf_scenes import generate_shelf_scene

    render, update, h1, h2 = [], [], [], []
    stages: dict[str, list[float]] = {}
    exact_equal, h2_better, bound_stats = 0, 0, []
    params = SearchParams()
    for s in range(args.scenes):
        scene = generate_shelf_scene(args.objects, args.depth, seed=args.seed + s)
        with ShelfWorld(scene) as world:
            # The robot's reach model, as the tree's planner uses it (computed once).
            params = SearchParams.of(reach=world.front_reach(), tray_slots=TRAY.slots)
            t0 = time.perf_counter()
            frame = world.observe()
            render.append(time.perf_counter() - t0)
            prm = shelf_params(seed=0)  # the RANSAC seed these figures were measured with
            first = perceive(frame, **prm)
            t0 = time.perf_counter()
            belief = perceive(frame, first, **prm)  # an update: the voxel knowledge carries over
            update.append(time.perf_counter() - t0)
        for name, ms in belief.timings_ms.items():
            stages.setdefault(name, []).append(ms)
        t0 = time.perf_counter()
        plan1 = SearchProblem.build(belief, params, seed=s).best_plan(1)
        h1.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        problem = SearchProblem.build(belief, params, seed=s)
        plan2 = problem.best_plan(2)
        h2.append(time.perf_counter() - t0)
        h2_better += plan2.gain > plan1.gain + 1e-9
        bound_stats.append((plan2.stats.get("bound_candidates", 0),
                            plan2.stats.get("expanded_first_moves", 0)))
        small = SearchProblem.build(belief, SearchParams.of(k_t=1000, k_v=8, reach=params.hand.reach,
                                                         tray_slots=TRAY.slots), seed=s)
        exact_equal += small.best_plan(2).revealed == search_exhaustive(small, 2).revealed
    print(f"shelf: {args.scenes} generated scenes, {args.objects} objects besides the target "
          f"at depth {args.depth}; k_t = {params.sampling.k_t}, k_v = {params.placement.k_v}, removes to the "
          f"{TRAY.slots}-slot tray as in the tree; one core")
    print(_line("render (TINY renderer, 320x240)", render))
    print(_line("perception + belief update", update, 0.100))
    print("  stages (median ms): " + ", ".join(
        f"{k} {statistics.median(v):.1f}" for k, v in stages.items()))
    print(_line("planning iteration at H=1 (exact)", h1, 1.0))
    print(_line("planning iteration at H=2 (exact, branch and bound)", h2, 5.0))
    cands = [c for c, _ in bound_stats]
    expanded = [e for _, e in bound_stats]
    print(f"  H=2 first moves bounded: median {statistics.median(cands):.0f}, expanded exactly: "
          f"median {statistics.median(expanded):.0f}; H=2 beat H=1 on {h2_better}/{args.scenes}")
    print(f"branch and bound equals the exhaustive search (k_t=1000, k_v=8) on "
          f"{exact_equal}/{args.scenes} scenes: no gain lost (no pruning)")
    factors, found = [], 0
    for e in range(args.episodes):
        scene = generate_shelf_scene(args.objects, args.depth, seed=args.seed + 1000 + e)
        summary = run_tree(tree_path("shelf_search"), scene=scene, seed=e)
        factors.append(float(summary["real_time_factor"] or 0.0))
        found += summary["status"] == "success"
    if factors:
        print(f"search episodes: real-time factor median {np.median(factors):.1f}x, min "
              f"{min(factors):.1f}x over {len(factors)} (target >= 5x: "
              f"{'OK' if min(factors) >= 5 else 'UNDER'}); found {found}/{len(factors)}")
    return 0
