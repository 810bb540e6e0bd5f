"""Benchmark: what a sorting episode costs as the work grows (target: >= 10x real time at 36).

Runs a sorting tree (default ``sort``) on generated scenes of each ``--bricks``
size at ``--density`` bricks/m² in pybullet DIRECT mode on one BLAS thread,
and prints per size: bricks sorted, manipulations per sorted brick, simulated
and wall seconds, the real-time factor, and where the wall time went:

* ``physics`` -- pybullet steps (the world's physics step),
* ``ik`` -- inverse kinematics (the Panda's IK solves; motion planning and reach checks),
* ``render`` -- the head camera's renders,
* ``perception`` -- the tabletop pipeline (render excluded),
* ``grasps`` -- grasp feasibility of every brick (``list_pickable``),
* ``choice`` -- ranking perturbations with the push model (``choose_perturbation``),
* ``tree`` -- everything else: ticking the tree, primitives' own geometry, bookkeeping.

    bt-clutter bench sorting --bricks 6 12 18 36 [--seed 0] [--density 857.1] [--tree sort]
        [--fast] [--repeat N]

Wall figures depend on the machine and its load (say so when reporting them);
counts (sorted, manipulations) do not.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from bt_clutter.benchmarks.single_core import reexec_single_core

STAGES = ("physics", "ik", "render", "perception", "grasps", "choice")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--density", type=float, default=857.1)
    parser.add_argument("--bricks", type=int, nargs="+", default=[18], metavar="N",
                        help="scene sizes to run, one episode each (default 18)")
    parser.add_argument("--tree", default="sort", help="tree file or shipped tree name")
    parser.add_argument("--max-ticks", type=int, default=40000)
    parser.add_argument("--repeat", type=int, default=1, metavar="N",
                        help="run each size N times (the same episode: wall times vary with the "
                             "machine, counts do not) and report the median and the range")
    parser.add_argument("--fast", action="store_true",
                        help="run the tabletop world with its faster physics options "
                             "(sleep_resting, freeze_sorted, coarser IK: see "
                             "sim.tabletop), whatever the tree's world says; "
                             "the efficient tree (sort) sets them itself")


@contextmanager
def _timing(spent: dict[str, float]) -> Iterator[None]:
    """Accumulate wall seconds per stage by wrapping the functions that do the work."""
    from bt_clutter.perception import tabletop as pipeline
    from bt_clutter.sim import camera, panda, tabletop
    from bt_clutter.tasks import sorting

    wrapped: list[tuple[Any, str, Callable[..., Any]]] = []
    inner: list[float] = []  # time of nested stages, per open stage (exclusive timing)

    def wrap(owner: Any, name: str, stage: str) -> None:
        original = getattr(owner, name)

        def timed(*a: Any, **k: Any) -> Any:
            start = time.perf_counter()
            inner.append(0.0)
            try:
                return original(*a, **k)
            finally:
                elapsed = time.perf_counter() - start
                nested = inner.pop()
                spent[stage] += elapsed - nested  # IK inside a reach check counts as IK
                if inner:
                    inner[-1] += elapsed

        wrapped.append((owner, name, original))
        setattr(owner, name, timed)

    wrap(tabletop.TabletopWorld, "_physics_step", "physics")
    wrap(panda.PandaRobot, "_solve_ik", "ik")
    wrap(camera.Camera, "render", "render")
    wrap(pipeline, "run_pipeline", "perception")
    wrap(sorting.ListPickable, "update", "grasps")
    wrap(sorting.ChoosePerturbation, "update", "choice")
    try:
        yield
    finally:
        for owner, name, original in reversed(wrapped):
            setattr(owner, name, original)


def fast_world_params() -> dict[str, Any]:
    """The tabletop world's faster physics options, all on (as ``trees/sort.yaml`` sets them)."""
    from bt_clutter.sim import tabletop

    return {"sleep_resting": True, "freeze_sorted": True,
            "ik_path_step": tabletop.FAST_PATH_STEP, "ik_iterations": tabletop.FAST_IK_ITERATIONS}


def run_size(args: argparse.Namespace, bricks: int) -> dict[str, Any]:
    """One episode of ``bricks`` bricks; its summary and wall seconds per stage."""
    from bt_clutter.experiments.sorting import piled_for
    from bt_clutter.runner import run_tree
    from bt_clutter.sim.scenes import generate_scene

    # As many piled bricks per brick as the experiment's 18-brick scenes have.
    piled = min(round(piled_for(args.density) * bricks / 18), bricks - 2)
    scene = generate_scene(n_bricks=bricks, density=args.density, piled=piled, seed=args.seed)
    spent: dict[str, float] = defaultdict(float)
    with _timing(spent):
        summary = run_tree(args.tree, scene=scene, seed=args.seed, max_ticks=args.max_ticks,
                           world_params=fast_world_params() if args.fast else None)
    return {"summary": summary, "spent": dict(spent)}


def main(args: argparse.Namespace) -> int:
    if args.repeat < 1:
        print(f"error: --repeat must be at least 1, got {args.repeat}", file=sys.stderr)
        return 2
    argv = ["bench", "sorting", "--seed", str(args.seed), "--density", str(args.density),
            "--bricks", *[str(b) for b in args.bricks], "--tree", args.tree,
            "--max-ticks", str(args.max_ticks), "--repeat", str(args.repeat)] + (
                ["--fast"] * bool(args.fast))
    code = reexec_single_core(argv)
    if code is not None:
        return code
    print(f"sorting, tree {args.tree}, {args.density} bricks/m^2, seed {args.seed}, one BLAS "
          "thread; " + ("one episode per size" if args.repeat == 1
                        else f"each size's episode {args.repeat} times")
          + (", fast physics options" if args.fast else ""))
    rows = []
    for n in args.bricks:
        # The median run by wall time stands for the size (its stages are printed).
        runs = sorted((run_size(args, n) for _ in range(args.repeat)),
                      key=lambda r: float(r["summary"]["wall_time_s"]))
        result = runs[len(runs) // 2]
        s, spent = result["summary"], result["spent"]
        m = s["metrics"]
        sim, wall = float(s["sim_time_s"]), float(s["wall_time_s"])
        sorted_ = int(m.get("sorted_correctly") or 0)
        shares = {k: spent.get(k, 0.0) for k in STAGES}
        shares["tree"] = max(0.0, wall - sum(shares.values()))
        rows.append((n, s, m, sim, wall, sorted_, shares))
        note = "" if s["status"] == "success" else f"  ({s['status']}: {s['reason']})"
        per = m.get("manipulations", 0) / sorted_ if sorted_ else float("nan")
        spread = ""
        if len(runs) > 1:
            factors = [float(r["summary"]["sim_time_s"]) / float(r["summary"]["wall_time_s"])
                       for r in runs]
            spread = f" (median of {len(runs)} runs; {min(factors):.1f}x-{max(factors):.1f}x)"
        print(f"  {n} bricks: sorted {sorted_}/{m.get('objects')}, {per:.2f} manipulations per "
              f"sorted brick, {sim:.1f} s simulated in {wall:.1f} s wall: "
              f"{sim / wall:.1f}x real time{spread}{note}", flush=True)
    print()
    print("wall seconds (share) per stage:")
    print(f"{'bricks':>6}" + "".join(f"{k:>14}" for k in (*STAGES, "tree")))
    for n, _s, _m, _sim, wall, _sorted, shares in rows:
        print(f"{n:>6}" + "".join(f"{shares[k]:>8.1f} ({100 * shares[k] / wall:>2.0f}%)"
                                  for k in (*STAGES, "tree")))
    print("target: >= 10x real time at 36 bricks")
    return 0
