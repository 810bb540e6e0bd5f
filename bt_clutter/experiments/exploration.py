"""Thesis chapter 3 grid experiments (Figs 3.4-3.7): ``bt-clutter experiment exploration``.

Every episode runs the shipped tree ``explore.yaml`` (Algorithm 1 as a tree:
observe, plan, raise the horizon on zero gain, relocate through the
``grid.relocate`` primitive) on a generated grid, through the same runner as
``bt-clutter run``. The tree's planning node reports the executed plans per
horizon and the planning time in the run's metrics.

    bt-clutter experiment exploration --figure all --workers 2 --out out/exploration

runs the episodes on the experiment engine (``results.jsonl``, one row per
episode, ``--resume``, ``--backend ray``; :mod:`bt_clutter.experiments.engine`)
and writes from those rows alone ``episodes.csv``, per figure ``fig3_X.csv``
and ``fig3_X.png``, and a Markdown report ``exploration.md`` with the
reproduced numbers next to the thesis' ones (``bt-clutter experiment report
DIR`` redraws them). Every episode's seed derives from ``--seed``, the grid
size, the object count and the placement index, so results do not depend on
``--workers`` or the backend.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments import engine
from bt_clutter.experiments.backends import Backend
from bt_clutter.experiments.engine import Experiment, Job, execute, run_sweep
from bt_clutter.experiments.results import Results

# The random baseline is capped at this many actions (it may never finish).
MAX_ACTIONS = 1000
# Tree parameters of each reading of Algorithm 1 (README: "Exploration as the thesis
# wrote it"): the project's default, and the thesis' literal one (--thesis).
READINGS: dict[str, dict[str, Any]] = {
    "default": {},
    "thesis": {"plan_length": "exact", "observe": "after_plan", "random_rule": "uniform"},
}
# Longest horizon the adaptive planner tries before "no valid moves".
MAX_HORIZON = 12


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
    reading: str = "default"  # key of READINGS: how the tree reads Algorithm 1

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

    @property
    def job(self) -> Job:
        """The engine's job: the ``explore`` tree on this task's grid with its planner."""
        max_iterations = -(-MAX_ACTIONS // self.h0) if self.planner == "random" else MAX_ACTIONS
        return Job(
            f"{self.rows}x{self.cols}-k{self.objects}-{self.planner}-h{self.h0}-p{self.placement}"
            + ("" if self.reading == "default" else f"-{self.reading}"),
            seed=self.planner_seed, tree="explore",
            scene={"rows": self.rows, "cols": self.cols, "objects": self.objects,
                   "seed": self.world_seed},
            params={"planner": self.planner, "h0": self.h0, "stop_when": "explored",
                    "max_horizon": MAX_HORIZON, "max_iterations": max_iterations,
                    **READINGS[self.reading]},
            labels={"rows": self.rows, "cols": self.cols, "objects": self.objects,
                    "placement": self.placement, "planner": self.planner, "h0": self.h0,
                    "world_seed": self.world_seed, "reading": self.reading})


def episode_summary(job: Job) -> dict[str, Any]:
    """Run ``explore.yaml`` on the job's generated grid and planner; the run summary."""
    from bt_clutter.runner import run_tree
    from bt_clutter.shipped import tree_path
    from bt_clutter.sim.grid_world import generate_grid

    g = job.scene
    grid = generate_grid(g["rows"], g["cols"], g["objects"], g["seed"],
                         target=job.params.get("stop_when") == "target")
    return run_tree(tree_path(job.tree or "explore"), scene=grid, seed=job.seed,
                    params=dict(job.params), pins=dict(job.pins))


def stop_reason(summary: dict[str, Any], stop_when: str = "explored") -> str:
    """``explored`` / ``target found``, or why the tree stopped short."""
    if summary["status"] == "success":
        return "target found" if stop_when == "target" else "explored"
    reason = str(summary["reason"])
    return "action limit" if reason.startswith("no progress after") else reason


def episode(job: Job) -> dict[str, Any]:
    """Run one episode; a flat row (the engine adds the job's labels in front)."""
    summary = episode_summary(job)
    m = summary["metrics"]
    why = stop_reason(summary, str(job.params.get("stop_when", "explored")))
    row: dict[str, Any] = {
        "status": why if why == "explored" else f"incomplete: {why}", "stop_reason": why,
        "actions": m["actions"], "iterations": m.get("plans", 0),
        "planning_ms": m.get("planning_ms", 0.0), "unknown_cells": m["unknown_cells"],
        "explored": int(m["explored"]),
        "max_horizon": max((h for h in range(1, MAX_HORIZON + 1) if m.get(f"plans_h{h}")),
                           default=0),
    }
    for h in range(1, 7):
        row[f"plans_h{h}"] = m.get(f"plans_h{h}", 0)
    row["plans_h7plus"] = sum(m.get(f"plans_h{h}", 0) for h in range(7, MAX_HORIZON + 1))
    return row


def run_task(task: Task) -> dict[str, Any]:
    """One episode run here, without the engine: its row (labels included)."""
    return execute(episode, task.job)


def figure_tasks(fig: str, seed: int, placements: int | None,
                 reading: str = "default") -> list[Task]:
    n = placements if placements is not None else THESIS_PLACEMENTS[fig]
    return [replace(t, reading=reading) for t in _figure_tasks(fig, seed, n)]


def _figure_tasks(fig: str, seed: int, n: int) -> list[Task]:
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


def unique_tasks(figs: Sequence[str], seed: int, placements: int | None,
                 reading: str = "default") -> list[Task]:
    """The tasks of ``figs`` in figure order, each once (3.7 reuses 3.6's adaptive runs)."""
    tasks: list[Task] = []
    seen: set[Task] = set()
    for fig in figs:
        for t in figure_tasks(fig, seed, placements, reading):
            if t not in seen:
                seen.add(t)
                tasks.append(t)
    return tasks


def run_tasks(tasks: Sequence[Task], out_dir: str | Path, *, backend: Backend | None = None,
              config: dict[str, Any] | None = None, resume: bool = False,
              progress: bool = True) -> list[dict[str, Any]]:
    """Run the episodes on the engine (default: one local worker), rows in task order."""
    results = run_sweep(EXPERIMENT, [t.job for t in tasks], out_dir,
                        config=config if config is not None else {"tasks": len(tasks)},
                        backend=backend, resume=resume, progress=progress)
    return results.rows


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
            # The thesis averages over every placement; a random run that did not
            # finish (action cap, or stuck) is censored: counted with the actions it took.
            paired = [i for i in ad if i in rn]
            a_all = float(np.mean([ad[i]["actions"] for i in paired])) if paired else math.nan
            r_all = float(np.mean([rn[i]["actions"] for i in paired])) if paired else math.nan
            out.append({"objects": k, "n": len(ad), "both_explored": len(both),
                        "adaptive_explored": sum(r["explored"] for r in ad.values()),
                        "random_explored": sum(r["explored"] for r in rn.values()),
                        "random_censored": sum(not r["explored"] for r in rn.values()),
                        "adaptive_actions_mean": a_mean, "random_actions_mean": r_mean,
                        "ratio": r_mean / a_mean if both and a_mean > 0 else math.nan,
                        "adaptive_actions_all": a_all, "random_actions_all": r_all,
                        "ratio_all": r_all / a_all if paired and a_all > 0 else math.nan})
    elif fig == "3.6":
        for k in range(4, 15):
            d = {"objects": k}
            for planner in ("adaptive", "fixed"):
                rs = [r for r in _select(rows, rows=4, cols=4, objects=k, planner=planner, h0=1)
                      if r["placement"] < p]
                d["n"] = len(rs)
                d[f"{planner}_explored"] = sum(r["explored"] for r in rs)
                d[f"{planner}_no_moves"] = sum(r["stop_reason"] == "no valid moves" for r in rs)
                d[f"{planner}_no_informative"] = sum(r["stop_reason"] == "no informative moves"
                                                     for r in rs)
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
        h0s = [d["h0"] for d in summary]
        f, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
        a.errorbar(h0s, [d["iterations_mean"] for d in summary], [d["iterations_std"] for d in summary],
                   marker="o", capsize=3, label="Total iterations")
        a.errorbar(h0s, [d["actions_mean"] for d in summary], [d["actions_std"] for d in summary],
                   marker="s", capsize=3, label="Total actions")
        a.set_xlabel("Starting horizon H0")
        a.set_xticks(h0s)
        a.legend()
        a.set_title("(a) iterations and actions")
        b.errorbar(h0s, [d["planning_ms_mean"] for d in summary],
                   [d["planning_ms_std"] for d in summary], marker="o", capsize=3)
        b.set_xlabel("Starting horizon H0")
        b.set_ylabel("Planning time per episode (ms)")
        b.set_xticks(h0s)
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


def figure_report(fig: str, summary: Sequence[dict[str, Any]]) -> str:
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
            ["objects", "n", "explored adaptive", "explored random", "random censored", "both",
             "ratio (both explored)", "actions adaptive (all)", "actions random (all)",
             "ratio (all placements)"],
            [[d["objects"], d["n"], d["adaptive_explored"], d["random_explored"],
              d["random_censored"], d["both_explored"], fmt_number(d["ratio"]),
              fmt_number(d["adaptive_actions_all"]), fmt_number(d["random_actions_all"]),
              fmt_number(d["ratio_all"])] for d in summary]))
        lines += ["", "Ratio of mean actions random/adaptive, over the placements both planners "
                  "explored fully, and over all placements as the thesis averages (a censored "
                  f"random run, unexplored when it stopped or hit {MAX_ACTIONS} actions, counts "
                  "with the actions it took: the ratio is then a lower bound)."]
    elif fig == "3.6":
        lines.append(markdown_table(
            ["objects", "n", "actions adaptive", "actions fixed", "unexplored adaptive",
             "unexplored fixed", "explored adaptive", "explored fixed", "adaptive: no valid moves",
             "adaptive: no informative moves"],
            [[d["objects"], d["n"],
              fmt_mean_std(d["adaptive_actions_mean"], d["adaptive_actions_std"]),
              fmt_mean_std(d["fixed_actions_mean"], d["fixed_actions_std"]),
              fmt_mean_std(d["adaptive_unknown_cells_mean"], d["adaptive_unknown_cells_std"]),
              fmt_mean_std(d["fixed_unknown_cells_mean"], d["fixed_unknown_cells_std"]),
              d["adaptive_explored"], d["fixed_explored"], d["adaptive_no_moves"],
              d["adaptive_no_informative"]]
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


def report(results: Results, out_dir: Path) -> str:
    """Per figure a CSV, a PNG and a Markdown section, from the results file alone."""
    from bt_clutter.experiments.stats import write_csv

    config = results.config
    figs, placements, rows = list(config["figures"]), config["placements"], results.rows
    write_csv(out_dir / "episodes.csv", rows)
    ok = results.finished
    sections = ["# Exploration in clutter — thesis chapter 3 grid experiments", "",
                f"Seed {config['seed']}, {len(ok)} episodes; gain model: optimistic line of sight; "
                + ("the thesis' literal reading of Algorithm 1 (plans of exactly H moves, one "
                   "look after each plan, uniform random baseline). "
                   if config.get("reading") == "thesis" else
                   "the project's default reading (shortest plans of maximal gain, a look after "
                   "every move). ")
                + "Planning time is this machine's wall clock (Python), the thesis' is MATLAB.",
                ""]
    if results.shortfall("episodes"):
        sections += [results.shortfall("episodes") + "; the figures use the rest.", ""]
    for fig in figs:
        summary = summarise(fig, ok, placements)
        name = "fig" + fig.replace(".", "_")
        write_csv(out_dir / f"{name}.csv", summary)
        if fig != "3.3":
            plot(fig, summary, out_dir / f"{name}.png")
        sections.append(figure_report(fig, summary))
    markdown = "\n".join(sections)
    (out_dir / "exploration.md").write_text(markdown, encoding="utf-8")
    return markdown


EXPERIMENT = Experiment("exploration", episode=episode, report=report,
                        wall_clock=("wall_time_s", "planning_ms"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--figure", default="all", choices=(*FIGURES, "3.3", "all"),
                        help="which thesis figure to reproduce (default: all)")
    parser.add_argument("--seed", type=int, default=0, help="base seed of every placement")
    parser.add_argument("--out", default="out/exploration", help="output directory")
    parser.add_argument("--placements", type=int, default=None,
                        help="placements per condition (default: the thesis' 5/50/20/20)")
    engine.add_arguments(parser)
    parser.add_argument("--thesis", action="store_true",
                        help="Algorithm 1 as the thesis wrote it: plans of exactly H moves, "
                             "one look after each plan (gain at its end), the random baseline "
                             "uniform over valid moves")


def main(args: argparse.Namespace) -> int:
    figs = ["3.3", *FIGURES] if args.figure == "all" else [args.figure]
    reading = "thesis" if getattr(args, "thesis", False) else "default"
    tasks = unique_tasks(figs, args.seed, args.placements, reading)
    config = {"figures": figs, "seed": args.seed, "placements": args.placements,
              "reading": reading}
    return engine.main_from(args, EXPERIMENT, [t.job for t in tasks], args.out, config,
                            "exploration.md, episodes.csv, fig3_*.csv/png")


if __name__ == "__main__":  # pragma: no cover
    engine.run_script(argparse.ArgumentParser(description="Thesis chapter 3 grid experiments"),
                      add_arguments, main)
