"""Thesis chapter 3 grid experiments (Figs 3.4-3.7): ``bt-clutter experiment exploration``.

Thousands of episodes would be slow through the YAML tree, so they run the
same parts directly: :func:`explore_episode` is Algorithm 1's loop over the
grid world, the ``grid`` perception, the ``grid.relocate`` primitive and the
planners of :mod:`bt_clutter.planners.exploration` — exactly what
``trees/explore.yaml`` wires together (a test checks both give the same
actions on the same seed).

    bt-clutter experiment exploration --figure all --workers 2 --out out/exploration

writes, per figure, ``fig3_X.csv`` (one row per episode), ``fig3_X.png`` and
a Markdown report ``exploration.md`` with the reproduced numbers next to the
thesis' ones. Every episode's seed derives from ``--seed``, the figure and the
placement index, so results do not depend on ``--workers``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.planners.exploration import (
    Knowledge,
    PlanResult,
    plan,
    plan_adaptive,
    valid_moves,
)

STOP_WHEN = ("explored", "target")


@dataclass
class EpisodeResult:
    """How one exploration episode went (planner view + ground truth at the end)."""

    status: str  # "explored" | "target found" | "incomplete: <reason>"
    stop_reason: str  # explored | target found | no valid moves | no information gain | ...
    actions: int = 0
    iterations: int = 0  # planning iterations (plans executed)
    planning_seconds: float = 0.0
    horizons: list[int] = field(default_factory=list)  # horizon of each executed plan
    unknown_cells: int = 0  # ground truth: cells never seen
    explored: bool = False
    target_found: bool = False
    moves: list[tuple[tuple[int, int], tuple[int, int]]] = field(default_factory=list)


def _done(belief: Any, stop_when: str, target_label: str) -> bool:
    if stop_when == "target":
        return belief.find(target_label) is not None
    return belief.explored


def explore_episode(world: Any, planner: str = "adaptive", h0: int = 2, *,
                    rng: np.random.Generator | None = None, model: str = "optimistic",
                    stop_when: str = "explored", target_label: str = "target",
                    max_horizon: int | None = None, max_iterations: int = 1000,
                    max_actions: int = 1000, duration: float = 1.0) -> EpisodeResult:
    """Algorithm 1 on a grid world: observe, plan (raising the horizon on zero gain), act.

    ``planner``: ``adaptive`` (Algorithm 1), ``fixed`` (horizon ``h0``, stops at
    zero gain) or ``random`` (random valid sequences of ``h0`` moves, needs
    ``rng``). Every move goes through the ``grid.relocate`` primitive and is
    followed by an observation, as in ``trees/explore.yaml``.
    """
    from bt_clutter.perception.grid import grid_perception
    from bt_clutter.primitives.grid_relocate import GridRelocate

    if stop_when not in STOP_WHEN:
        raise ValueError(f"stop_when must be one of {STOP_WHEN}, got {stop_when!r}")
    relocate = GridRelocate()
    belief = grid_perception(world.observe(), None)
    result = EpisodeResult(status="", stop_reason="")
    while True:
        if _done(belief, stop_when, target_label):
            result.stop_reason = "target found" if stop_when == "target" else "explored"
            break
        if result.iterations >= max_iterations:
            result.stop_reason = "iteration limit"
            break
        if result.actions >= max_actions:
            result.stop_reason = "action limit"
            break
        k = belief.knowledge()
        step: PlanResult
        if planner == "adaptive":
            step = plan_adaptive(k, h0, model, max_horizon)
        else:
            step = plan(planner, k, h0, rng, model, max_horizon)
        result.planning_seconds += step.seconds
        if step.exhausted or (planner != "random" and step.gain == 0):
            result.stop_reason = stop_reason(planner, k)
            break
        result.iterations += 1
        result.horizons.append(step.horizon)
        for move in step.moves:
            p = relocate.plan(belief, [list(move[0]), list(move[1])], duration=duration)
            for _ in relocate.execute(world.robot, p):
                pass
            result.actions += 1
            result.moves.append(move)
            belief = grid_perception(world.observe(), belief)
    m = world.metrics()
    result.unknown_cells = int(m["unknown_cells"])
    result.explored = bool(m["explored"])
    result.target_found = bool(m.get("target_found", False))
    done = result.stop_reason in ("explored", "target found")
    result.status = result.stop_reason if done else f"incomplete: {result.stop_reason}"
    return result


def stop_reason(planner: str, k: Knowledge) -> str:
    """Why a planner stopped short: no move at all, or (fixed horizon) none with gain."""
    if planner == "fixed" and valid_moves(k):
        return "no information gain"
    return "no valid moves"


# --- experiments -----------------------------------------------------------------

FIGURES = ("3.4", "3.5", "3.6", "3.7")
# Placements per condition in the thesis (3.4: 5, 3.5: 50, 3.6/3.7: 20).
THESIS_PLACEMENTS = {"3.3": 50, "3.4": 5, "3.5": 50, "3.6": 20, "3.7": 20}


@dataclass(frozen=True)
class Task:
    """One episode to run: a grid placement and a planner configuration."""

    rows: int
    cols: int
    objects: int
    placement: int
    planner: str
    h0: int
    seed: int

    @property
    def world_seed(self) -> int:
        """The same placement for every planner (paired comparisons)."""
        ss = np.random.SeedSequence([self.seed, self.rows, self.cols, self.objects, self.placement])
        return int(ss.generate_state(1)[0])

    @property
    def planner_seed(self) -> int:
        ss = np.random.SeedSequence([self.seed, 1, self.rows, self.cols, self.objects,
                                     self.placement, self.h0])
        return int(ss.generate_state(1)[0])


def run_task(task: Task) -> dict[str, Any]:
    """Run one episode; a flat CSV row."""
    from bt_clutter.sim.grid_world import make_grid

    world = make_grid(None, task.world_seed, rows=task.rows, cols=task.cols, objects=task.objects)
    rng = np.random.default_rng(task.planner_seed)
    r = explore_episode(world, task.planner, task.h0, rng=rng)
    row: dict[str, Any] = {
        "rows": task.rows, "cols": task.cols, "objects": task.objects,
        "placement": task.placement, "planner": task.planner, "h0": task.h0,
        "world_seed": task.world_seed, "status": r.status, "stop_reason": r.stop_reason,
        "actions": r.actions, "iterations": r.iterations,
        "planning_ms": 1000.0 * r.planning_seconds, "unknown_cells": r.unknown_cells,
        "explored": int(r.explored), "horizons": " ".join(map(str, r.horizons)),
        "max_horizon": max(r.horizons, default=0),
    }
    for h in range(1, 7):
        row[f"plans_h{h}"] = sum(1 for x in r.horizons if x == h)
    row["plans_h7plus"] = sum(1 for x in r.horizons if x >= 7)
    return row


def figure_tasks(fig: str, seed: int, placements: int | None) -> list[Task]:
    n = placements if placements is not None else THESIS_PLACEMENTS[fig]
    out: list[Task] = []
    if fig == "3.3":
        out += [Task(3, 4, 6, p, "adaptive", 2, seed) for p in range(n)]
    elif fig == "3.4":
        out += [Task(3, 4, 5, p, "adaptive", h0, seed) for h0 in (1, 2, 3, 4) for p in range(n)]
    elif fig == "3.5":
        out += [Task(3, 4, k, p, planner, 2, seed) for k in range(2, 10)
                for planner in ("adaptive", "random") for p in range(n)]
    elif fig == "3.6":
        out += [Task(4, 4, k, p, planner, 1, seed) for k in range(4, 15)
                for planner in ("adaptive", "fixed") for p in range(n)]
    elif fig == "3.7":
        out += [Task(4, 4, k, p, "adaptive", 1, seed) for k in range(4, 13) for p in range(n)]
    else:
        raise ValueError(f"unknown figure {fig!r}; expected one of {FIGURES}")
    return out


def run_tasks(tasks: Sequence[Task], workers: int = 1, progress: bool = True) -> list[dict[str, Any]]:
    """Run the episodes (in parallel over ``workers`` processes), rows in task order."""
    from bt_clutter.experiments.progress import Progress

    rows: list[dict[str, Any]] = []
    with Progress(len(tasks), "exploration episodes", enabled=progress) as bar:
        if workers <= 1:
            for t in tasks:
                rows.append(run_task(t))
                bar.update()
        else:
            chunk = max(1, min(64, len(tasks) // (workers * 8) or 1))
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for row in pool.map(run_task, tasks, chunksize=chunk):
                    rows.append(row)
                    bar.update()
    return rows


def _select(table: Sequence[dict[str, Any]], **where: Any) -> list[dict[str, Any]]:
    return [r for r in table if all(r[k] == v for k, v in where.items())]


def _ms(values: Sequence[float]) -> tuple[float, float]:
    from bt_clutter.experiments.stats import mean_std

    return mean_std(values)


def summarise(fig: str, rows: Sequence[dict[str, Any]], n: int | None) -> list[dict[str, Any]]:
    """The figure's numbers: one dict per plotted point."""
    p = n if n is not None else THESIS_PLACEMENTS[fig]
    out: list[dict[str, Any]] = []
    if fig in ("3.3", "3.4"):
        objects, h0s = (6, (2,)) if fig == "3.3" else (5, (1, 2, 3, 4))
        for h0 in h0s:
            rs = [r for r in rows if (r["rows"], r["cols"], r["objects"], r["planner"], r["h0"])
                == (3, 4, objects, "adaptive", h0) and r["placement"] < p]
            d: dict[str, Any] = {"h0": h0, "n": len(rs), "explored": sum(r["explored"] for r in rs)}
            for m in ("iterations", "actions", "planning_ms", "unknown_cells"):
                d[f"{m}_mean"], d[f"{m}_std"] = _ms([r[m] for r in rs])
            out.append(d)
    elif fig == "3.5":
        for k in range(2, 10):
            ad = {r["placement"]: r for r in _select(rows, rows=3, cols=4, objects=k,
                                                      planner="adaptive", h0=2) if r["placement"] < p}
            rn = {r["placement"]: r for r in _select(rows, rows=3, cols=4, objects=k,
                                                      planner="random", h0=2) if r["placement"] < p}
            both = [i for i in ad if i in rn and ad[i]["explored"] and rn[i]["explored"]]
            a_mean = float(np.mean([ad[i]["actions"] for i in both])) if both else math.nan
            r_mean = float(np.mean([rn[i]["actions"] for i in both])) if both else math.nan
            out.append({"objects": k, "n": len(ad), "both_explored": len(both),
                        "adaptive_explored": sum(r["explored"] for r in ad.values()),
                        "random_explored": sum(r["explored"] for r in rn.values()),
                        "adaptive_actions_mean": a_mean, "random_actions_mean": r_mean,
                        "ratio": r_mean / a_mean if both and a_mean > 0 else math.nan})
    elif fig == "3.6":
        for k in range(4, 15):
            d = {"objects": k}
            for planner in ("adaptive", "fixed"):
                rs = [r for r in _select(rows, rows=4, cols=4, objects=k, planner=planner, h0=1)
                      if r["placement"] < p]
                d["n"] = len(rs)
                d[f"{planner}_explored"] = sum(r["explored"] for r in rs)
                d[f"{planner}_no_moves"] = sum(r["stop_reason"] == "no valid moves" for r in rs)
                for m in ("actions", "unknown_cells"):
                    d[f"{planner}_{m}_mean"], d[f"{planner}_{m}_std"] = _ms([r[m] for r in rs])
            out.append(d)
    elif fig == "3.7":
        for k in range(4, 13):
            rs = [r for r in _select(rows, rows=4, cols=4, objects=k, planner="adaptive", h0=1)
                  if r["placement"] < p]
            d = {"objects": k, "n": len(rs)}
            for h in range(1, 7):
                d[f"h{h}_mean"] = float(np.mean([r[f"plans_h{h}"] for r in rs])) if rs else math.nan
            d["h7plus_mean"] = float(np.mean([r["plans_h7plus"] for r in rs])) if rs else math.nan
            out.append(d)
    return out


def plot(fig: str, summary: Sequence[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if fig == "3.4":
        h = [d["h0"] for d in summary]
        f, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
        a.errorbar(h, [d["iterations_mean"] for d in summary], [d["iterations_std"] for d in summary],
                   marker="o", capsize=3, label="Total iterations")
        a.errorbar(h, [d["actions_mean"] for d in summary], [d["actions_std"] for d in summary],
                   marker="s", capsize=3, label="Total actions")
        a.set_xlabel("Starting horizon H0")
        a.set_xticks(h)
        a.legend()
        a.set_title("(a) iterations and actions")
        b.errorbar(h, [d["planning_ms_mean"] for d in summary],
                   [d["planning_ms_std"] for d in summary], marker="o", capsize=3)
        b.set_xlabel("Starting horizon H0")
        b.set_ylabel("Planning time per episode (ms)")
        b.set_xticks(h)
        b.set_title("(b) planning time")
        f.suptitle("Fig. 3.4: 3x4 grid, 5 objects")
    elif fig == "3.5":
        f, a = plt.subplots(figsize=(5, 3.5))
        a.plot([d["objects"] for d in summary], [d["ratio"] for d in summary], marker="o")
        a.set_xlabel("Number of objects")
        a.set_ylabel("Actions ratio random / adaptive")
        a.set_title("Fig. 3.5: 3x4 grid, H0 = 2")
    elif fig == "3.6":
        k = [d["objects"] for d in summary]
        f, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
        for planner, label in (("adaptive", "Adaptive horizon"), ("fixed", "Fixed horizon of 1")):
            a.plot(k, [d[f"{planner}_actions_mean"] for d in summary], marker="o", label=label)
            b.plot(k, [d[f"{planner}_unknown_cells_mean"] for d in summary], marker="o", label=label)
        a.set_xlabel("Number of objects")
        a.set_ylabel("Average number of actions")
        b.set_xlabel("Number of objects")
        b.set_ylabel("Average unexplored cells")
        a.legend()
        f.suptitle("Fig. 3.6: 4x4 grid")
    elif fig == "3.7":
        k = [d["objects"] for d in summary]
        f, a = plt.subplots(figsize=(5, 3.5))
        for h in range(1, 7):
            ys = [d[f"h{h}_mean"] for d in summary]
            if any(y > 0 for y in ys):
                a.plot(k, ys, marker="o", label=f"Horizon = {h}")
        a.set_xlabel("Number of objects")
        a.set_ylabel("Plans per episode")
        a.legend()
        a.set_title("Fig. 3.7: horizon that produced the plan (4x4)")
    else:
        raise ValueError(fig)
    f.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    f.savefig(path, dpi=110)
    plt.close(f)
    return path


THESIS_TEXT = {
    "3.3": "Thesis (Fig. 3.3): one 3x4 grid with 6 objects, H0 = 2: explored with 6 actions "
           "in 1.4 s of planning (MATLAB).",
    "3.4": "Thesis (Fig. 3.4, 5 placements): iterations go down as H0 grows while actions rise "
           "monotonically (about 2-8 on the plot); planning time grows steeply with H0 "
           "(tens to ~400 s at H0 = 4).",
    "3.5": "Thesis (Fig. 3.5, 50 placements): random planning needs about 2x to 6x more actions "
           "than adaptive (ratio rising with clutter, 2-9 objects).",
    "3.6": "Thesis (Fig. 3.6, 20 placements): fixed horizon 1 takes fewer actions but leaves "
           "cells unexplored, more with clutter; adaptive completes unless no valid move is left "
           "(very cluttered grids).",
    "3.7": "Thesis (Fig. 3.7, 20 placements): horizons 2 and 3 are needed more often as clutter "
           "rises, while horizon 1 plans rise too (counts 0-4 per episode).",
}


def report(fig: str, summary: Sequence[dict[str, Any]]) -> str:
    """Markdown section of one figure: the reproduced numbers and the thesis' ones."""
    from bt_clutter.experiments.stats import fmt_mean_std, fmt_number, markdown_table

    title = {"3.3": "Fig. 3.3 example setting", "3.4": "Fig. 3.4 — starting horizon",
             "3.5": "Fig. 3.5 — random vs adaptive", "3.6": "Fig. 3.6 — adaptive vs fixed horizon 1",
             "3.7": "Fig. 3.7 — horizon that produced the plan"}[fig]
    lines = [f"## {title}", "", THESIS_TEXT[fig], ""]
    if fig in ("3.3", "3.4"):
        lines.append(markdown_table(
            ["H0", "n", "explored", "iterations", "actions", "planning ms / episode"],
            [[d["h0"], d["n"], d["explored"], fmt_mean_std(d["iterations_mean"], d["iterations_std"]),
              fmt_mean_std(d["actions_mean"], d["actions_std"]),
              fmt_mean_std(d["planning_ms_mean"], d["planning_ms_std"], 3)] for d in summary]))
    elif fig == "3.5":
        lines.append(markdown_table(
            ["objects", "n", "explored adaptive", "explored random", "both", "actions adaptive",
             "actions random", "ratio random/adaptive"],
            [[d["objects"], d["n"], d["adaptive_explored"], d["random_explored"],
              d["both_explored"], fmt_number(d["adaptive_actions_mean"]),
              fmt_number(d["random_actions_mean"]), fmt_number(d["ratio"])] for d in summary]))
        lines += ["", "Ratio of mean actions over the placements both planners explored fully "
                  "(random: sequences of 2 random valid moves, capped at 1000 actions)."]
    elif fig == "3.6":
        lines.append(markdown_table(
            ["objects", "n", "actions adaptive", "actions fixed", "unexplored adaptive",
             "unexplored fixed", "explored adaptive", "explored fixed", "adaptive: no valid moves"],
            [[d["objects"], d["n"],
              fmt_mean_std(d["adaptive_actions_mean"], d["adaptive_actions_std"]),
              fmt_mean_std(d["fixed_actions_mean"], d["fixed_actions_std"]),
              fmt_mean_std(d["adaptive_unknown_cells_mean"], d["adaptive_unknown_cells_std"]),
              fmt_mean_std(d["fixed_unknown_cells_mean"], d["fixed_unknown_cells_std"]),
              d["adaptive_explored"], d["fixed_explored"], d["adaptive_no_moves"]]
             for d in summary]))
    elif fig == "3.7":
        hs = [h for h in range(1, 7) if any(d[f"h{h}_mean"] > 0 for d in summary)]
        lines.append(markdown_table(
            ["objects", "n", *[f"H={h}" for h in hs], "H>=7"],
            [[d["objects"], d["n"], *[fmt_number(d[f"h{h}_mean"]) for h in hs],
              fmt_number(d["h7plus_mean"])] for d in summary]))
        lines += ["", "Mean number of executed plans per episode found at each horizon "
                  "(adaptive, H0 = 1)."]
    return "\n".join(lines) + "\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--figure", default="all", choices=(*FIGURES, "3.3", "all"),
                        help="which thesis figure to reproduce (default: all)")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="base seed of every placement")
    parser.add_argument("--out", default="out/exploration", help="output directory")
    parser.add_argument("--placements", type=int, default=None,
                        help="placements per condition (default: the thesis' 5/50/20/20)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    from bt_clutter.experiments.stats import write_csv

    figs = ["3.3", *FIGURES] if args.figure == "all" else [args.figure]
    tasks: list[Task] = []
    seen: set[Task] = set()
    for fig in figs:
        for t in figure_tasks(fig, args.seed, args.placements):
            if t not in seen:
                seen.add(t)
                tasks.append(t)
    rows = run_tasks(tasks, workers=max(1, args.workers), progress=not args.no_progress)
    out = Path(args.out)
    write_csv(out / "episodes.csv", rows)
    sections = ["# Exploration in clutter — thesis chapter 3 grid experiments", "",
                f"Seed {args.seed}, {len(rows)} episodes; gain model: optimistic line of sight. "
                "Planning time is this machine's wall clock (Python), the thesis' is MATLAB.", ""]
    for fig in figs:
        summary = summarise(fig, rows, args.placements)
        name = "fig" + fig.replace(".", "_")
        write_csv(out / f"{name}.csv", summary)
        if fig != "3.3":
            plot(fig, summary, out / f"{name}.png")
        sections.append(report(fig, summary))
    (out / "exploration.md").write_text("\n".join(sections), encoding="utf-8")
    print("\n".join(sections))
    print(f"wrote {out}/exploration.md, episodes.csv, fig3_*.csv/png")
    return 0


if __name__ == "__main__":  # pragma: no cover
    ap = argparse.ArgumentParser(description="Thesis chapter 3 grid experiments")
    add_arguments(ap)
    raise SystemExit(main(ap.parse_args()))
