"""Benchmark: sweep throughput of the experiment backends (episodes per minute).

Runs the same sorting episode ``--episodes`` times (one scene, one seed, so
every episode does the same work and the figures measure the backend, not
the luck of the draw) on

* one local worker process,
* ``--workers`` local worker processes (target: at least 1.8x one worker on 2 cores),
* a local Ray with ``--workers`` CPUs (target: at least 0.9x the local processes),

and prints episodes per minute for each and the two ratios. The rate is the
steady state, between the first and the last finished episode, so worker
start-up (about 2 s per process) and Ray's start (reported apart) do not
count against a sweep that runs for hours; the whole wall time is printed too.
Every episode's row must be the same, which the benchmark checks as well.

On a machine shared with other work the ratios say little by themselves, so
each line also prints the CPU the episodes got (their CPU seconds over the
wall time, in cores): two workers that got one core between them cannot run
twice as fast, whatever the backend. And the machine itself may not scale: a
baseline measured in the same run, ``--workers`` processes of a pure Python
loop against one, gives the compute ceiling of the machine in that moment
(1.67x to 2.03x seen on this project's 2-vCPU virtual machine), and the
episodes' ratio is printed against it. Episodes scale worse than the loop
here: their CPU seconds grow by about 40% when two run at once (memory and
cache contention; the loop stays in cache) while the backends keep both
cores busy.

    bt-clutter bench experiments [--episodes 8] [--workers 2] [--bricks 4] [--no-ray]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from bt_clutter.benchmarks.single_core import reexec_single_core
from bt_clutter.experiments.backends import Backend
from bt_clutter.experiments.engine import Episode, Job


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--episodes", type=int, default=8, help="episodes per backend (default 8)")
    parser.add_argument("--workers", type=int, default=2, help="parallel workers (default 2)")
    parser.add_argument("--bricks", type=int, default=4, help="bricks in the scene (default 4)")
    parser.add_argument("--density", type=float, default=276.5, help="bricks/m² (default 276.5)")
    parser.add_argument("--tree", default="sort", help="tree file or shipped name (default sort)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray backend")


def _argv(args: argparse.Namespace) -> list[str]:
    argv = ["bench", "experiments", "--episodes", str(args.episodes), "--workers",
            str(args.workers), "--bricks", str(args.bricks), "--density", str(args.density),
            "--tree", args.tree, "--seed", str(args.seed)]
    return argv + (["--no-ray"] if args.no_ray else [])


def _spin(iterations: int) -> float:
    """CPU-bound pure Python work; the CPU seconds it took."""
    start = time.process_time()
    total = 0
    for i in range(iterations):
        total += i * i
    return time.process_time() - start


def machine_ceiling(workers: int, iterations: int = 10_000_000) -> tuple[float, float]:
    """How much faster ``workers`` processes of :func:`_spin` finish ``2 * workers``
    tasks than one process finishes 2, and how much more CPU a task takes then:
    the parallel speed-up this machine allows, whatever the backend."""
    import multiprocessing

    rates, cpus = [], []
    for n in (1, workers):
        with multiprocessing.get_context("spawn").Pool(n) as pool:
            pool.map(_spin, [iterations // 10] * n)  # start the workers first
            start = time.perf_counter()
            cpu = pool.map(_spin, [iterations] * (2 * n))
            rates.append(2 * n / (time.perf_counter() - start))
            cpus.append(sum(cpu) / len(cpu))
    return rates[1] / rates[0], cpus[1] / cpus[0]


def timed_episode(job: Job) -> dict[str, Any]:
    """The sorting episode, with the CPU time its worker spent on it."""
    from bt_clutter.experiments import sorting

    start = time.process_time()
    row = sorting.episode(job)
    row["cpu_s"] = time.process_time() - start
    return row


def measure(backend: Backend, jobs: list[Job], episode: Episode) -> dict[str, float]:
    """Run ``jobs`` on ``backend``: wall time, steady episodes/min, cores used, rows."""
    from bt_clutter.experiments.engine import comparable, error_row, execute

    start = time.perf_counter()
    stamps: list[float] = []
    rows = []
    for _, row in backend.run(execute, episode, jobs, error_row):
        stamps.append(time.perf_counter())
        rows.append(row)
    wall = time.perf_counter() - start - float(getattr(backend, "init_seconds", 0.0))
    workers = backend.workers
    span = stamps[-1] - stamps[min(workers, len(stamps)) - 1]
    ran = len(stamps) - min(workers, len(stamps))
    steady = 60.0 * ran / span if span > 0 and ran > 0 else float("nan")
    keys = comparable([{k: v for k, v in r.items() if k != "job"} for r in rows],
                      ("wall_time_s", "cpu_s"))
    cpu = sum(float(r.get("cpu_s") or 0.0) for r in rows)
    return {"wall_s": wall, "per_min": steady, "whole_per_min": 60.0 * len(rows) / wall,
            "cores": cpu / wall, "cpu_per_episode": cpu / len(rows),
            "errors": float(sum(r.get("status") == "error" for r in rows)),
            "distinct_rows": float(len({repr(k) for k in keys}))}


def main(args: argparse.Namespace) -> int:
    code = reexec_single_core(_argv(args))
    if code is not None:
        return code
    if args.episodes < 2 * args.workers or args.workers < 1:
        print("error: --episodes must be at least twice --workers", flush=True)
        return 2
    from bt_clutter.experiments import sorting
    from bt_clutter.experiments.backends import LocalBackend, RayBackend

    with tempfile.TemporaryDirectory(prefix="bench-experiments-") as tmp:
        (job,) = sorting.make_jobs({"sort": args.tree}, [args.density], args.bricks, 1,
                                   args.seed, "color", None, Path(tmp))
    jobs = [replace(job, id=f"copy{i}") for i in range(args.episodes)]
    print(f"{args.episodes} x the same episode: {args.tree} on {args.bricks} bricks at "
          f"{args.density} bricks/m² (seed {job.seed}), one BLAS thread per worker")
    runs: list[tuple[str, Backend]] = [("local, 1 worker", LocalBackend(1)),
                                       (f"local, {args.workers} workers",
                                        LocalBackend(args.workers))]
    if not args.no_ray:
        if RayBackend.available():
            runs.append((f"ray, {args.workers} CPUs", RayBackend(None, args.workers)))
        else:
            print("ray: not installed (pip install 'bt-clutter[ray]'), skipped")
    figures: dict[str, dict[str, float]] = {}
    for name, backend in runs:
        figures[name] = m = measure(backend, jobs, timed_episode)
        extra = (f", Ray start {backend.init_seconds:.1f} s not counted"
                 if isinstance(backend, RayBackend) else "")
        print(f"  {name:<18} {m['per_min']:6.2f} episodes/min steady "
              f"({m['whole_per_min']:.2f} over the whole {m['wall_s']:.1f} s{extra}); "
              f"episodes got {m['cores']:.2f} cores ({m['cpu_per_episode']:.1f} CPU s each); "
              f"{int(m['errors'])} errors, {int(m['distinct_rows'])} distinct row(s)")
    one, many = figures[runs[0][0]], figures[runs[1][0]]
    ceiling, cpu_growth = machine_ceiling(args.workers)
    speedup = many["per_min"] / one["per_min"]
    print(f"  {args.workers} workers / 1 worker: {speedup:.2f}x "
          f"(target >= {0.9 * args.workers:.1f}x on {args.workers} free cores)")
    print(f"  machine baseline, {args.workers} processes of a pure Python loop / 1: "
          f"{ceiling:.2f}x (CPU per task x{cpu_growth:.2f}); episodes reach "
          f"{speedup / ceiling:.0%} of it")
    if len(runs) > 2:
        ray = figures[runs[2][0]]
        print(f"  ray / local, {args.workers} workers: {ray['per_min'] / many['per_min']:.2f}x "
              "(target >= 0.9x)")
    print("  (figures from a shared machine are noisy; the counts are not)")
    return 0
