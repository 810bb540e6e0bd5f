"""Benchmark of contextual object search against the issue's speed targets.

Prints figures (it is not a timed test):

1. one loopy-BP solve on the 4x5 grid, 6 states per cell, 190 pairwise
   factors (target <= 10 ms; factorgraph 0.0.3 took 0.61 s), on the prior and
   on a first view's evidence, against a per-message Python loop of the same
   algorithm measured in the same run;
2. one contextual-SC decision (target <= 0.5 s): the decision after the first
   categorization, on sampled worlds;
3. with ``--growth N``: on 4x5, 5x6 and 6x8 grids (target <= 0.5 s on each), the
   first decision and the one after the first categorization (which weighs moves),
   wall and CPU time, LBP solves per decision and time per solve, against the old
   path (every solve alone in the log domain, no sharing, every move weighed) in
   the same run; ``--same-decisions N [--same-decisions-grid 6x8]``: every decision
   of whole searches, both ways (:mod:`bt_clutter.benchmarks.contextual_paths`);
4. with ``--experiment``: the 210-search x 4-planner thesis study with
   ``--workers`` processes (target <= 10 min with 2);
5. with ``--accuracy``: the accuracy table of ``docs/contextual-accuracy.md``
   (:mod:`bt_clutter.benchmarks.contextual_accuracy`): LBP against exact
   enumeration on 2x3 and 3x3, against long Gibbs runs on 4x5, on first views
   and after categorizations, for both shipped potential levels (minutes).

    bt-clutter bench contextual --worlds 20
    bt-clutter bench contextual --growth 5
    bt-clutter bench contextual --experiment --workers 2
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.cooccurrence.lbp import LBPSettings, loopy_bp
from bt_clutter.cooccurrence.mrf import PairwiseMRF, grid_mrf


def _stats(name: str, seconds: list[float], target: float | None = None) -> str:
    ms = sorted(1000.0 * s for s in seconds)
    p95 = ms[min(len(ms) - 1, int(0.95 * len(ms)))]
    text = (f"{name}: mean {statistics.fmean(ms):.2f} ms, median {statistics.median(ms):.2f} ms, "
            f"p95 {p95:.2f} ms, max {ms[-1]:.2f} ms over {len(ms)} runs")
    if target is not None:
        text += f" (target <= {1000 * target:.0f} ms: {'OK' if ms[-1] <= 1000 * target else 'OVER'})"
    return text


def _time(fn: Callable[[], object], n: int,
          clock: Callable[[], float] = time.perf_counter) -> list[float]:
    out = []
    for _ in range(n):
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return out


def _cpu(fn: Callable[[], object], n: int) -> str:
    """Median CPU time of this process per call (a loaded machine inflates wall time)."""
    return f"CPU median {1000 * statistics.median(_time(fn, n, time.process_time)):.2f} ms"


def loop_bp(mrf: PairwiseMRF, allowed: np.ndarray, settings: LBPSettings) -> np.ndarray:
    """The same synchronous damped sum-product, one message at a time (the baseline)."""
    m, n = mrf.n_vars, mrf.n_states
    psi = mrf.dense
    with np.errstate(divide="ignore"):
        log_u = np.log(allowed.astype(float))
    msg = {(i, j): np.zeros(n) for i in range(m) for j in range(m) if i != j}
    for _ in range(settings.max_iter):
        incoming = {j: log_u[j] + sum(msg[(k, j)] for k in range(m) if k != j) for j in range(m)}
        new = {}
        delta = 0.0
        for (i, j), old in msg.items():
            cav = incoming[i] - msg[(j, i)]
            p = np.exp(cav - cav.max())
            v = np.log(p @ psi[i, j])
            v -= v[0]
            v = (1 - settings.damping) * v + settings.damping * old
            delta = max(delta, float(np.abs(v - old).max()))
            new[(i, j)] = v
        msg = new
        if delta < settings.tol:
            break
    b = log_u + np.array([sum(msg[(k, j)] for k in range(m) if k != j) for j in range(m)])
    p = np.exp(b - b.max(axis=1, keepdims=True))
    return p / p.sum(axis=1, keepdims=True)


def bench_lbp(repeats: int) -> None:
    from bt_clutter.experiments.contextual import Search, world_spec
    from bt_clutter.perception.contextual import contextual_perception
    from bt_clutter.sim.contextual_grid import ContextualGridWorld

    model = default_context()
    mrf = grid_mrf(model, 4, 5)
    assert mrf.n_states == 6 and len(mrf.pairs) == 190
    settings = LBPSettings()
    job = Search(0, "contextual-sc", objects=15, depth=2)
    spec = world_spec("default", 4, 5, 15, 2, job.world_seed)
    state = contextual_perception(ContextualGridWorld(spec, model).observe(), None).contextual.state
    evidence = state.evidence().allowed(20, 6)
    for name, allowed in (("prior", np.ones((20, 6), dtype=bool)), ("first view", evidence)):
        r = loopy_bp(mrf, allowed, settings)
        vec = _time(partial(loopy_bp, mrf, allowed, settings), repeats)
        slow = _time(partial(loop_bp, mrf, allowed, settings), max(2, repeats // 50))
        err = float(np.abs(loop_bp(mrf, allowed, settings) - r.marginals).max())
        same = (f"same marginals to {err:.1e}" if err < 1e-3 else
                f"marginals differ by up to {err:.2f}: the evidence is left-right symmetric and "
                "rounding breaks the symmetry towards a different (mirror) fixed point")
        print(_stats(f"LBP solve, 4x5, 6 states, 190 factors, {name} ({r.iterations} iterations,"
                     f" damping {settings.damping}, tol {settings.tol:g})", vec, 0.010)
              + f"; {_cpu(partial(loopy_bp, mrf, allowed, settings), repeats)}")
        print(f"  per-message loop of the same algorithm: median "
              f"{1000 * statistics.median(slow):.1f} ms -> vectorised is "
              f"{statistics.median(slow) / statistics.median(vec):.0f}x faster ({same}); "
              "factorgraph 0.0.3: 610 ms (issue)")
    # a decision's conditioned solves (each visible object as each category), batched
    from bt_clutter.cooccurrence.lbp_batch import loopy_bp_batch

    base = state.evidence()
    masks = np.stack([base.with_state(state.object_at(c).origin, q).allowed(20, 6)
                      for c in state.uncategorized_visible() for q in range(1, 6)])
    reps = max(3, repeats // 20)
    batched = _time(partial(loopy_bp_batch, mrf, masks, settings), reps)
    solo = _time(lambda: [loopy_bp(mrf, a, settings) for a in masks], reps)
    err = max(float(np.abs(a.marginals - loopy_bp(mrf, m, settings).marginals).max())
              for a, m in zip(loopy_bp_batch(mrf, masks, settings), masks, strict=True))
    per = 1000 * statistics.median(batched) / len(masks)
    print(f"LBP solves of one first decision ({len(masks)} conditioned evidence sets), batched: "
          f"median {1000 * statistics.median(batched):.1f} ms, {per:.2f} ms per solve "
          f"(target <= 10 ms: {'OK' if per <= 10 else 'OVER'}); one at a time "
          f"{1000 * statistics.median(solo):.1f} ms ({statistics.median(solo) / statistics.median(batched):.2f}x); "
          f"same marginals to {err:.1e}")
    from bt_clutter.cooccurrence.lbp_linear import loopy_bp_linear_batch

    linear = _time(partial(loopy_bp_linear_batch, mrf, masks, settings), reps)
    gaps = [float(np.abs(a.marginals - loopy_bp(mrf, m, settings).marginals).max())
            for a, m in zip(loopy_bp_linear_batch(mrf, masks, settings), masks, strict=True)]
    per = 1000 * statistics.median(linear) / len(masks)
    cpu = statistics.median(_time(partial(loopy_bp_linear_batch, mrf, masks, settings), reps,
                                  time.process_time))
    print(f"  the same, batched in the linear domain (the solver's kernel): median "
          f"{1000 * statistics.median(linear):.1f} ms ({1000 * cpu / len(masks):.2f} ms CPU per "
          f"solve), {per:.2f} ms per solve (target <= 10 ms: "
          f"{'OK' if per <= 10 else 'OVER'}), {statistics.median(batched) / statistics.median(linear):.2f}x "
          f"the log-domain batch; marginals within {statistics.median(gaps):.1e} (median), "
          f"{max(gaps):.1e} (max) of the solo log-domain solves")


def bench_decision(worlds: int) -> None:
    from bt_clutter.experiments.contextual import Search, world_spec
    from bt_clutter.perception.contextual import contextual_perception
    from bt_clutter.planners.contextual import decide
    from bt_clutter.sim.contextual_grid import ContextualGridWorld

    model = default_context()
    first, second, solves = [], [], []
    cpu: tuple[list[float], list[float]] = ([], [])
    for k in range(worlds):
        job = Search(k, "contextual-sc", objects=14 + k % 3, depth=1 + k % 3)
        spec = world_spec("default", 4, 5, job.objects, job.depth, job.world_seed)
        world = ContextualGridWorld(spec, model)
        b = contextual_perception(world.observe(), None).contextual
        t0, c0 = time.perf_counter(), time.process_time()
        d = decide(b, "contextual-sc")
        first.append(time.perf_counter() - t0)
        cpu[0].append(time.process_time() - c0)
        assert d.action is not None and d.action.kind == "categorize"
        cell = d.action.cells[0]
        b2 = b.with_categories({b.state.occupants[cell]: spec.objects[b.state.cell(cell)].category})
        t0, c0 = time.perf_counter(), time.process_time()
        d2 = decide(b2, "contextual-sc")
        second.append(time.perf_counter() - t0)
        cpu[1].append(time.process_time() - c0)
        solves.append(d2.solves)
    for name, wall, c in (("first decision (categorize which object)", first, cpu[0]),
                          ("decision after the first categorization", second, cpu[1])):
        print(_stats(f"contextual-SC {name}", wall, 0.5)
              + f"; CPU median {1000 * statistics.median(c):.0f} ms, max {1000 * max(c):.0f} ms")
    print(f"  LBP solves per decision: mean {statistics.fmean(solves):.0f}, max {max(solves)}")


GROWTH_GRIDS = ((4, 5), (5, 6), (6, 8))


def _decide_both_ways(state: object, model: object, mrf: PairwiseMRF, new_first: bool
                      ) -> dict[bool, tuple[Any, float, float, int]]:
    """One contextual-SC decision on fresh solvers, the new way (linear-domain batched,
    shared solves, pruned moves) and the old (one log-domain solve at a time, every move
    weighed), in the given order: ``{new: (decision, wall s, CPU s, LBP iterations)}``."""
    from bt_clutter.beliefs.contextual import ContextualBelief
    from bt_clutter.cooccurrence.solver import Solver
    from bt_clutter.planners.contextual import decide

    out = {}
    for new in ((True, False) if new_first else (False, True)):
        solver = Solver(mrf, batch=new, symmetry=new)
        b = ContextualBelief.create(state, model, solver=solver)  # type: ignore[arg-type]
        before = solver.stats.iterations
        t0, c0 = time.perf_counter(), time.process_time()
        d = decide(b, "contextual-sc", prune=new)
        out[new] = (d, time.perf_counter() - t0, time.process_time() - c0,
                    solver.stats.iterations - before)
        assert d.action is not None
    return out


def bench_growth(worlds: int) -> None:
    """How a contextual-SC decision's cost grows with the grid, on sampled worlds (objects
    as dense as the prior makes them; target at depth 2): the first decision (which
    object to categorize) and the one after that categorization (which weighs every
    move against the others). Each is made the new way and the old way in the same run,
    in alternating order; decision time (wall and CPU), LBP solves per decision and time
    per solve, and how often the two chose the same action."""
    from bt_clutter.perception.contextual import contextual_perception
    from bt_clutter.sim.contextual_grid import ContextualGridWorld, sample_spec

    model = default_context()
    for rows, cols in GROWTH_GRIDS:
        mrf = grid_mrf(model, rows, cols)
        runs: dict[tuple[str, bool], list[tuple[Any, float, float, int]]] = {}
        same = {"first": 0, "after": 0}
        for k in range(worlds):
            spec = sample_spec(model, rows, cols, objects=(1, rows * cols), depth=2, seed=100 + k)
            state = contextual_perception(ContextualGridWorld(spec, model).observe(),
                                          None).contextual.state
            first = _decide_both_ways(state, model, mrf, k % 2 == 0)
            cell = first[True][0].action.cells[0]
            after = state.with_category(state.occupants[cell],
                                        model.state_of(spec.objects[state.cell(cell)].category))
            second = _decide_both_ways(after, model, mrf, k % 2 == 1)
            for name, got in (("first", first), ("after", second)):
                for new in (True, False):
                    runs.setdefault((name, new), []).append(got[new])
                same[name] += (got[True][0].action.kind, got[True][0].action.cells) == \
                    (got[False][0].action.kind, got[False][0].action.cells)
        for name, title in (("first", "first decision"),
                            ("after", "decision after the first categorization (weighs moves)")):
            fresh, stale = runs[(name, True)], runs[(name, False)]
            wall = [r[1] for r in fresh]
            cpu = [r[2] for r in fresh]
            solves = [r[0].solves for r in fresh]
            per_solve = 1000 * sum(cpu) / max(1, sum(solves))
            print(_stats(f"contextual-SC {title}, {rows}x{cols} ({rows * cols} cells)", wall, 0.5)
                  + f"; {statistics.fmean(solves):.0f} LBP solves per decision "
                  f"({sum(r[3] for r in fresh) / max(1, sum(solves)):.0f} iterations each), "
                  f"{per_solve:.1f} ms CPU per solve")
            old_cpu = [r[2] for r in stale]
            print(f"  CPU time of this process per decision: median "
                  f"{1000 * statistics.median(cpu):.0f} ms, max {1000 * max(cpu):.0f} ms (wall "
                  f"time above includes waiting for a core); the old path: "
                  f"{statistics.fmean(r[0].solves for r in stale):.0f} solves, CPU median "
                  f"{1000 * statistics.median(old_cpu):.0f} ms, max {1000 * max(old_cpu):.0f} ms, "
                  f"wall median {1000 * statistics.median(r[1] for r in stale):.0f} ms -> "
                  f"{statistics.median(old_cpu) / statistics.median(cpu):.2f}x the new path's "
                  f"CPU median; the same action in {same[name]} of {worlds} worlds")


def bench_experiment(workers: int, searches: int) -> None:
    import tempfile

    from bt_clutter.experiments.backends import LocalBackend
    from bt_clutter.experiments.contextual import run_searches, thesis_searches

    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        rows = run_searches(thesis_searches(searches, 0), out, backend=LocalBackend(workers),
                            progress=False)
        wall = time.perf_counter() - t0
    load = os.getloadavg()[0]
    verdict = "OK" if wall <= 600 else "OVER"
    print(f"thesis study, {searches} searches x 4 planners, {workers} local workers: "
          f"{wall:.0f} s (target <= 600 s: {verdict}); load average at the end {load:.1f} on "
          f"{os.cpu_count()} cores")
    print(f"  {sum(int(r.get('found', 0)) for r in rows)}/{len(rows)} searches found the target")


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--repeats", type=int, default=200, help="LBP solves timed (default 200)")
    ap.add_argument("--worlds", type=int, default=20, help="worlds for the decision timing")
    ap.add_argument("--growth", type=int, default=0, metavar="WORLDS",
                    help="also time first decisions on 4x5, 5x6 and 6x8 grids, WORLDS each "
                    "(how the cost grows with cells)")
    ap.add_argument("--same-decisions", type=int, default=0, metavar="SEARCHES",
                    help="also run the first SEARCHES thesis searches per contextual planner "
                    "with the solver's batched, shared solves and with the old path, and "
                    "compare them (minutes)")
    ap.add_argument("--same-decisions-grid", default="4x5", metavar="ROWSxCOLS",
                    help="--same-decisions on the thesis' 4x5 worlds (default) or on the "
                    "scaling study's 5x6, 6x7 or 6x8 worlds")
    ap.add_argument("--same-decisions-kernel", choices=("linear", "log"), default="linear",
                    help="--same-decisions: the new path's batched LBP in the linear domain "
                    "(the default solver) or in the log domain (exact: the old path's arithmetic)")
    ap.add_argument("--experiment", action="store_true",
                    help="also time the 210 x 4 thesis study (minutes)")
    ap.add_argument("--searches", type=int, default=210, help="searches per planner (--experiment)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (--experiment)")
    ap.add_argument("--accuracy", action="store_true",
                    help="also measure the accuracy table of docs/contextual-accuracy.md "
                    "(LBP vs exact on 2x3, 3x3, vs long Gibbs on 4x5; about 10 minutes)")
    ap.add_argument("--accuracy-worlds", type=int, default=30,
                    help="worlds per small grid in --accuracy (default 30)")
    ap.add_argument("--accuracy-big-worlds", type=int, default=6,
                    help="4x5 worlds in --accuracy (default 6)")


def main(args: argparse.Namespace) -> int:
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores "
          "(timings on a shared machine are noisy)")
    bench_lbp(args.repeats)
    bench_decision(args.worlds)
    if args.growth:
        bench_growth(args.growth)
    if args.same_decisions:
        from bt_clutter.benchmarks.contextual_paths import bench_same_decisions

        bench_same_decisions(args.same_decisions, grid=args.same_decisions_grid,
                             kernel=args.same_decisions_kernel)
    if args.accuracy:
        from bt_clutter.benchmarks import contextual_accuracy

        contextual_accuracy.main(args.accuracy_worlds, args.accuracy_big_worlds, 64, 1500)
    if args.experiment:
        bench_experiment(args.workers, args.searches)
    return 0
