"""Whole searches with the solver's batched, shared solves against the old path.

``bt-clutter bench contextual --same-decisions N [--same-decisions-grid 6x8]``
runs the first ``N`` searches per contextual planner of the thesis study (or of
the scaling study's grid) twice in this process: as shipped, and
with every solver built the old way (each evidence set solved alone, no
sharing between renamed categories: ``Solver(batch=False, symmetry=False)``).
The searches must agree in everything the experiment reports about them; the
planning time and the LBP solves show what the new path saves.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

KEYS = ("found", "moves", "decisions", "categorized_objects", "lbp_nonconverged",
        "lbp_retried", "lbp_gibbs")
PLANNERS = ("contextual-sc", "contextual-mc", "contextual-sc-per-action")


@contextlib.contextmanager
def old_path() -> Iterator[None]:
    """Every :class:`Solver` built inside solves one evidence set at a time, unshared."""
    from bt_clutter.cooccurrence.solver import Solver

    init = Solver.__post_init__

    def post_init(self: Solver) -> None:
        self.batch = False
        self.symmetry = False
        init(self)

    Solver.__post_init__ = post_init  # type: ignore[method-assign]
    try:
        yield
    finally:
        Solver.__post_init__ = init  # type: ignore[method-assign]


def bench_same_decisions(searches: int, seed: int = 0, grid: str = "4x5") -> None:
    """``grid`` 4x5: the thesis study's worlds; another grid of the scaling study
    (5x6, 6x7, 6x8): its worlds, with contextual-SC and contextual-MC."""
    from bt_clutter.experiments.contextual import (
        SCALING,
        episode,
        scaling_searches,
        thesis_searches,
    )

    if grid == "4x5":
        jobs = thesis_searches(searches, seed, planners=PLANNERS)
    else:
        shape = tuple(int(v) for v in grid.split("x"))
        if shape not in [(r, c) for r, c, _, _ in SCALING]:
            raise ValueError(f"grid {grid} is not one of the scaling study's")
        jobs = [j for j in scaling_searches(searches, seed)
                if (j.rows, j.cols) == shape and j.planner in PLANNERS]
    rows: list[tuple[str, dict[str, Any], dict[str, Any]]] = []
    for job in jobs:
        new = episode(job.job)
        with old_path():
            old = episode(job.job)
        rows.append((job.planner, new, old))
    same = [all(n[k] == o[k] for k in KEYS) for _, n, o in rows]
    print(f"whole searches, new solver vs the old path: {sum(same)}/{len(rows)} identical in "
          f"{', '.join(KEYS)} ({grid}, {searches} per planner, seed {seed})")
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
              f"({100 * (1 - s_new / max(s_old, 1)):.0f} % fewer), max decision "
              f"{max(n['max_decision_ms'] for n, _ in mine):.0f} vs "
              f"{max(o['max_decision_ms'] for _, o in mine):.0f} ms")
    for (planner, n, o), ok in zip(rows, same, strict=True):
        if not ok:
            print(f"  differs: {planner} {[(k, n[k], o[k]) for k in KEYS if n[k] != o[k]]}")
