"""Whole searches with the solver's batched, shared solves against the old path.

``bt-clutter bench contextual --same-decisions N [--same-decisions-grid 6x8]``
runs the first ``N`` searches per contextual planner of the thesis study (or of
the scaling study's grid) twice in this process: as shipped, and
with every solver built the old way (each evidence set solved alone in the log
domain, no sharing between renamed categories:
``Solver(batch=False, symmetry=False)``), and the decisions weighing every move
to the end (``plan_branch(prune=False)``).
The searches must agree in what they did (target found, moves, decisions,
objects categorized); the LBP fallback counts are compared separately, since
the linear-domain kernel (:mod:`~bt_clutter.cooccurrence.lbp_linear`) converges
some evidence sets that the log-domain one needs a damped retry for.

Every decision of every search is timed, wall and CPU time of this process
(the ``plan_search`` calls from one decision to the next, as the run's
``max_decision_ms`` counts them), so the figures are over whole searches, not
first decisions only.
"""

from __future__ import annotations

import contextlib
import functools
import statistics
import time
from collections.abc import Iterator, Sequence
from typing import Any

ACTS = ("found", "moves", "decisions", "categorized_objects")
FALLBACKS = ("lbp_nonconverged", "lbp_retried", "lbp_gibbs")
KEYS = ACTS + FALLBACKS
PLANNERS = ("contextual-sc", "contextual-mc", "contextual-sc-per-action")
Timed = tuple[float, float, str, int, int]  # wall s, CPU s, branch, solves, non-converged


@contextlib.contextmanager
def old_path() -> Iterator[None]:
    """Every :class:`Solver` built inside solves one evidence set at a time, unshared, and
    the search tree's decisions weigh every move to the end (no pruning)."""
    import bt_clutter.tasks.contextual as task
    from bt_clutter.cooccurrence.solver import Solver

    init = Solver.__post_init__
    plan = task.plan_branch

    def post_init(self: Solver) -> None:
        self.batch = False
        self.symmetry = False
        init(self)

    Solver.__post_init__ = post_init  # type: ignore[method-assign]
    task.plan_branch = functools.partial(plan, prune=False)
    try:
        yield
    finally:
        Solver.__post_init__ = init  # type: ignore[method-assign]
        task.plan_branch = plan


@contextlib.contextmanager
def log_kernel() -> Iterator[None]:
    """Every :class:`Solver` built inside runs its batched solves in the log domain
    (``Solver(linear=False)``): the new path's exact variant."""
    from bt_clutter.cooccurrence.solver import Solver

    init = Solver.__post_init__

    def post_init(self: Solver) -> None:
        self.linear = False
        init(self)

    Solver.__post_init__ = post_init  # type: ignore[method-assign]
    try:
        yield
    finally:
        Solver.__post_init__ = init  # type: ignore[method-assign]


@contextlib.contextmanager
def timed_decisions(out: list[Timed]) -> Iterator[None]:
    """Append ``(wall s, CPU s, branch, LBP solves, non-converged solves)`` of every
    decision the search tree makes: the ``plan_search`` branches and horizons tried from
    one chosen action to the next."""
    import bt_clutter.tasks.contextual as task

    inner = task.plan_branch
    pending = [0.0, 0.0, 0, 0]

    def plan_branch(*args: Any, **kwargs: Any) -> Any:
        t0, c0 = time.perf_counter(), time.process_time()
        d = inner(*args, **kwargs)
        pending[0] += time.perf_counter() - t0
        pending[1] += time.process_time() - c0
        pending[2] += d.solves
        pending[3] += d.fallbacks
        if d.action is not None:
            out.append((pending[0], pending[1], d.branch, int(pending[2]), int(pending[3])))
            pending[:] = [0.0, 0.0, 0, 0]
        return d

    task.plan_branch = plan_branch
    try:
        yield
    finally:
        task.plan_branch = inner


def _sign_test(a: int, b: int) -> float:
    """Two-sided sign test: how likely a split at least this uneven is under 50:50."""
    from math import comb

    n, k = a + b, min(a, b)
    return min(1.0, 2 * sum(comb(n, i) for i in range(k + 1)) / 2 ** n)


def _ms(values: list[float]) -> str:
    if not values:
        return "-"
    return f"{1000 * statistics.median(values):.0f} / {1000 * max(values):.0f}"


def bench_same_decisions(searches: int, seed: int = 0, grid: str = "4x5",
                         kernel: str = "linear", planners: Sequence[str] = PLANNERS) -> None:
    """``grid`` 4x5: the thesis study's worlds; another grid of the scaling study
    (5x6, 6x7, 6x8): its worlds, with contextual-SC and contextual-MC. ``kernel``: the
    new path's batched LBP, ``linear`` (the default solver) or ``log``."""
    from bt_clutter.experiments.contextual import (
        SCALING,
        episode,
        scaling_searches,
        thesis_searches,
    )

    if grid == "4x5":
        jobs = thesis_searches(searches, seed, planners=planners)
    else:
        shape = tuple(int(v) for v in grid.split("x"))
        if shape not in [(r, c) for r, c, _, _ in SCALING]:
            raise ValueError(f"grid {grid} is not one of the scaling study's")
        jobs = [j for j in scaling_searches(searches, seed)
                if (j.rows, j.cols) == shape and j.planner in planners]
    rows: list[tuple[str, dict[str, Any], dict[str, Any]]] = []
    timing: dict[tuple[str, bool], list[Timed]] = {}
    for k, job in enumerate(jobs):
        for new_path in ((True, False) if k % 2 == 0 else (False, True)):  # alternate order
            times = timing.setdefault((job.planner, new_path), [])
            if new_path:
                with log_kernel() if kernel == "log" else contextlib.nullcontext(), \
                        timed_decisions(times):
                    new = episode(job.job)
            else:
                with old_path(), timed_decisions(times):
                    old = episode(job.job)
        rows.append((job.planner, new, old))
    acts = [all(n[k] == o[k] for k in ACTS) for _, n, o in rows]
    falls = [all(n[k] == o[k] for k in FALLBACKS) for _, n, o in rows]
    print(f"whole searches, new solver ({kernel} kernel) vs the old path ({grid}, {searches} "
          f"per planner, seed {seed}): {sum(acts)}/{len(rows)} identical in {', '.join(ACTS)}; "
          f"{sum(falls)}/{len(rows)} in {', '.join(FALLBACKS)}")
    for planner in PLANNERS:
        mine = [(n, o) for p, n, o in rows if p == planner]
        if not mine:
            continue
        t_new = sum(n["planning_ms"] for n, _ in mine)
        t_old = sum(o["planning_ms"] for _, o in mine)
        s_new = sum(n["lbp_solves"] for n, _ in mine)
        s_old = sum(o["lbp_solves"] for _, o in mine)
        print(f"  {planner}: planning {t_new / 1000:.1f} s vs {t_old / 1000:.1f} s "
              f"({t_old / max(t_new, 1e-9):.2f}x), LBP solves {s_new} vs {s_old} "
              f"({100 * (1 - s_new / max(s_old, 1)):.0f} % fewer)")
        fewer = sum(n["moves"] < o["moves"] for n, o in mine)
        more = sum(n["moves"] > o["moves"] for n, o in mine)
        print(f"    moves: mean {statistics.fmean(n['moves'] for n, _ in mine):.2f} new, "
              f"{statistics.fmean(o['moves'] for _, o in mine):.2f} old; found "
              f"{sum(n['found'] for n, _ in mine)} / {sum(o['found'] for _, o in mine)} of "
              f"{len(mine)}; {fewer} searches with fewer moves, {more} with more"
              + (f" (sign test p = {_sign_test(fewer, more):.2f})" if fewer + more else ""))
        for new_path in (True, False):
            d = timing[(planner, new_path)]
            moves = [x for x in d if x[2] == "gain"]
            print(f"    {'new' if new_path else 'old'} path, {len(d)} decisions: median / max "
                  f"wall {_ms([x[0] for x in d])} ms, CPU {_ms([x[1] for x in d])} ms; the "
                  f"{len(moves)} that weigh moves (gain branch): wall {_ms([x[0] for x in moves])}"
                  f" ms, CPU {_ms([x[1] for x in moves])} ms")
            if d:
                top = max(d, key=lambda x: x[1])
                print(f"      slowest (CPU): {1000 * top[1]:.0f} ms, {top[2]} branch, {top[3]} "
                      f"solves, {top[4]} not converged by LBP (damped retry or Gibbs)")
        new_cpu = sorted(x[1] for x in timing[(planner, True)])
        old_cpu = sorted(x[1] for x in timing[(planner, False)])
        if new_cpu and old_cpu:
            print(f"    old / new CPU time: median {statistics.median(old_cpu) / statistics.median(new_cpu):.2f}x, "
                  f"max {old_cpu[-1] / new_cpu[-1]:.2f}x")
    for (planner, n, o), ok, fine in zip(rows, acts, falls, strict=True):
        if not (ok and fine):
            print(f"  differs: {planner} {[(k, n[k], o[k]) for k in KEYS if n[k] != o[k]]}")
