"""Contextual object search on the pybullet shelf: ``bt-clutter experiment contextual --world shelf``.

The same tree as the grid experiment (``trees/contextual_search.yaml``,
unchanged) rebound to the shelf world as ``bt-clutter run ... --world shelf``
rebinds it: categorized shelf scenes sampled from the default context's MRF
over ``columns`` x ``rows`` cells (front-view columns by depth rows;
:mod:`bt_clutter.sim.shelf_categories`), perception from rendered depth (the
voxel belief folded into the cells), the shelf categorizer and the Panda's
front pick-and-place / tray moves through the slots. Every planner searches
the same scenes (the scene's seed derives from the experiment seed and the
scene index only).

    bt-clutter experiment contextual --world shelf --searches 50 --workers 1

    bt-clutter experiment contextual --world shelf --rows 3 --shelf-objects 7 --depths 1 2

Reported per planner and target depth: target found within the move budget
(``--max-moves``; default 5 moves per depth row: 10 on 2 rows, 15 on 3), moves
until the target is visible (relocate + remove + replace + push, attempts
included), categorizations, failed actions by reason, dropped or knocked-over
objects; paired t-tests of moves between every pair of planners (scipy).
Output: ``results.jsonl``, ``searches.csv``, ``contextual_shelf.md``, ``moves.png``.
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments import engine
from bt_clutter.experiments.contextual import LABELS
from bt_clutter.experiments.contextual import PLANNERS as ALL_PLANNERS
from bt_clutter.experiments.contextual_report import select
from bt_clutter.experiments.engine import Experiment, Job
from bt_clutter.experiments.results import Results
from bt_clutter.experiments.stats import save_figure

# The shelf's planners: the thesis' (the POMCP peer is measured on the grid only).
PLANNERS = tuple(p for p in ALL_PLANNERS if not p.startswith("pomcp"))

# What counts as a move: every physical rearrangement, the relocate's push fallback too.
MOVE_SLOTS = ("relocate", "remove", "replace", "push")
MOVES_PER_ROW = 5  # the budget: 10 moves on 2 depth rows (issue 13), 15 on 3 (issue 24)
MAX_MOVES = 2 * MOVES_PER_ROW
# A search stops after this many decisions per move of the budget (a failed action is
# re-planned: each failure costs a decision). Moves past the budget still count in "moves";
# "found" needs moves <= budget.
STEPS_PER_MOVE = 3
MAX_STEPS = STEPS_PER_MOVE * MAX_MOVES


def budget(rows: int) -> int:
    """The default move budget of a shelf with ``rows`` depth rows."""
    return MOVES_PER_ROW * rows


@dataclass(frozen=True)
class ShelfSearch:
    index: int
    planner: str
    columns: int = 4
    rows: int = 2
    objects: int = 5  # besides the target (the shelf world's meaning)
    depth: int = 1
    seed: int = 0
    categorizer: str = "shelf"  # categorize slot: shelf (perception) | oracle
    max_moves: int = MAX_MOVES  # the budget "found" is counted within
    depth_noise: str = "kinect"  # the camera's (bt_clutter.experiments.noise)

    @property
    def max_steps(self) -> int:
        return STEPS_PER_MOVE * self.max_moves

    @property
    def scene_seed(self) -> int:
        ss = np.random.SeedSequence([self.seed, 13, self.columns, self.rows, self.objects,
                                     self.depth, self.index])
        return int(ss.generate_state(1)[0] % (2 ** 31))

    @property
    def job(self) -> Job:
        return Job(
            f"shelf-{self.columns}x{self.rows}-n{self.objects}-d{self.depth}-k{self.index}-"
            f"{self.planner}"
            + ("" if self.categorizer == "shelf" else f"-{self.categorizer}"),
            seed=self.scene_seed, tree="contextual_search",
            scene={"categorizer": self.categorizer},
            params={"planner": self.planner, "max_steps": self.max_steps},
            world_params={"context": "default", "columns": self.columns, "rows": self.rows,
                          "objects": self.objects, "target_depth": self.depth,
                          "depth_noise": self.depth_noise},
            labels={"index": self.index, "planner": self.planner, "columns": self.columns,
                    "rows": self.rows, "objects": self.objects, "depth": self.depth,
                    "categorizer": self.categorizer, "scene_seed": self.scene_seed,
                    "max_moves": self.max_moves})


def search_summary(job: Job, record: str | Path | None = None) -> dict[str, Any]:
    """``contextual_search.yaml`` rebound to the shelf (``--world shelf``); the run summary.

    The world's seed is the scene seed (same scene for every planner); the planner's
    randomness (the random baseline) comes from the same seed, as ``bt-clutter run --seed``."""
    from bt_clutter.runner import run_tree
    from bt_clutter.shipped import tree_path

    slots = {} if job.scene["categorizer"] == "shelf" else {
        "categorize": f"categorize.{job.scene['categorizer']}"}
    return run_tree(tree_path(job.tree or "contextual_search"), seed=job.seed,
                    params=dict(job.params), world_type="shelf",
                    world_params=dict(job.world_params), primitives=slots, record=record,
                    pins=dict(job.pins))


def episode(job: Job) -> dict[str, Any]:
    summary = search_summary(job)
    m = summary["metrics"]
    prims = summary.get("primitives", {})
    failures: dict[str, int] = {}
    for stats in prims.values():
        for reason, n in stats.get("failures", {}).items():
            failures[reason] = failures.get(reason, 0) + int(n)
    moves = sum(int(prims.get(s, {}).get("executions", 0)) for s in MOVE_SLOTS)
    found = bool(m.get("target_found")) and summary["status"] == "success"
    max_moves = int(job.labels.get("max_moves", MAX_MOVES))
    return {
        "status": summary["status"], "reason": summary["reason"],
        "target_category": m.get("target_category"), "found": int(found),
        "found_within_budget": int(found and moves <= max_moves),
        "moves": moves, "relocations": int(prims.get("relocate", {}).get("executions", 0)),
        "removals": int(prims.get("remove", {}).get("executions", 0)),
        "replacements": int(prims.get("replace", {}).get("executions", 0)),
        "pushes": int(prims.get("push", {}).get("executions", 0)),
        "categorize_actions": int(prims.get("categorize", {}).get("executions", 0)),
        "categorized_objects": int(m.get("categorized_objects", 0)),
        "failed_actions": sum(failures.values()),
        "failures": ";".join(f"{k}:{v}" for k, v in sorted(failures.items())),
        "dropped_objects": int(m.get("dropped_objects", 0)),
        "lost_objects": int(m.get("lost_objects", 0)),
        "knocked_over": int(m.get("knocked_over", 0)),
        "shelf_collisions": int(m.get("shelf_collisions", 0)),
        "decisions": int(m.get("decisions", 0)), "planning_ms": float(m.get("planning_ms", 0.0)),
        "ticks": summary["ticks"], "sim_time_s": summary["sim_time_s"],
    }


def searches(n: int, seed: int, columns: int = 4, rows: int = 2, objects: int = 5,
             categorizer: str = "shelf", planners: Sequence[str] = PLANNERS,
             depth_noise: str = "kinect", depths: Sequence[int] = (1,),
             max_moves: int | None = None) -> list[ShelfSearch]:
    """``n`` scenes per target depth, each searched by every planner (same scenes)."""
    moves = budget(rows) if max_moves is None else max_moves
    return [ShelfSearch(k, p, columns, rows, objects, d, seed, categorizer, moves,
                        depth_noise=depth_noise)
            for d in depths for k in range(n) for p in planners]


def paired(rows_a: Sequence[dict[str, Any]], rows_b: Sequence[dict[str, Any]]) -> Any:
    """Paired t-test of moves on the scenes where both planners found the target (moves
    to find are undefined where one did not; the table counts those apart)."""
    from bt_clutter.experiments.stats import paired_ttest

    a = {r["index"]: r for r in rows_a if int(r["found"])}
    b = {r["index"]: r for r in rows_b if int(r["found"])}
    keys = sorted(k for k in a if k in b)
    return paired_ttest([a[k]["moves"] for k in keys], [b[k]["moves"] for k in keys])


def totals(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for p in PLANNERS:
        rs = select(rows, planner=p)
        if not rs:
            continue
        moves = [float(r["moves"]) for r in rs if int(r["found"])] or [float("nan")]
        out.append({"planner": p, "n": len(rs),
                    "found": sum(int(r["found"]) for r in rs),
                    "within": sum(int(r["found_within_budget"]) for r in rs),
                    "moves_mean": float(np.mean(moves)), "moves_median": float(np.median(moves)),
                    "moves_std": float(np.std(moves, ddof=1)) if len(moves) > 1 else float("nan"),
                    "categorize_actions": float(np.mean([r["categorize_actions"] for r in rs])),
                    "categorized_objects": float(np.mean([r["categorized_objects"] for r in rs])),
                    "failed_actions": float(np.mean([r["failed_actions"] for r in rs])),
                    "dropped": sum(int(r["dropped_objects"]) + int(r["lost_objects"]) for r in rs),
                    "knocked_over": sum(int(r["knocked_over"]) for r in rs)})
    return out


def failure_counts(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, int]]:
    out: dict[str, dict[str, int]] = {}
    for r in rows:
        d = out.setdefault(r["planner"], {})
        for item in filter(None, str(r.get("failures", "")).split(";")):
            k, _, v = item.partition(":")
            d[k] = d.get(k, 0) + int(v)
    return out


def plot_moves(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Moves per planner, one box per target depth side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    present = [p for p in PLANNERS if select(rows, planner=p)]
    depths = sorted({int(r["depth"]) for r in rows})
    width = 0.8 / len(depths)
    fig, ax = plt.subplots(figsize=(6.0 + 1.5 * (len(depths) - 1), 3.6))
    for j, depth in enumerate(depths):
        at = [r for r in rows if int(r["depth"]) == depth]
        pos = [i + 1 + (j - (len(depths) - 1) / 2) * width for i in range(len(present))]
        box = ax.boxplot([[r["moves"] for r in select(at, planner=p) if int(r["found"])] or [0]
                          for p in present],
                         positions=pos, widths=width * 0.9, showmeans=True, patch_artist=True)
        for patch in box["boxes"]:
            patch.set_facecolor(f"C{j}")
            patch.set_alpha(0.5)
        if len(depths) > 1:
            ax.plot([], [], color=f"C{j}", lw=6, alpha=0.5, label=f"target depth {depth}")
    ax.set_xticks(range(1, len(present) + 1), [LABELS[p] for p in present])
    budget_moves = int(rows[0].get("max_moves", MAX_MOVES)) if rows else MAX_MOVES
    ax.axhline(budget_moves, color="grey", ls=":", lw=1)
    if len(depths) > 1:
        ax.legend(loc="upper right", fontsize=8)
    n = len(select(rows, planner=present[0], depth=depths[0])) if present else 0
    ax.set_ylabel("moves until the target is visible\n(searches that found it)")
    grid = f"{rows[0]['columns']}x{rows[0]['rows']}" if rows else ""
    where = "" if len(depths) > 1 else f", target depth {depths[0]}"
    ax.set_title(f"Contextual search on the {grid} pybullet shelf{where}\n({n} scenes per "
                 + ("planner and depth)" if len(depths) > 1 else "planner)"), fontsize=10)
    return save_figure(fig, path, 120)


def report_from_rows(rows: Sequence[dict[str, Any]], out: Path) -> str:
    from bt_clutter.experiments.stats import fmt_number, markdown_table

    out.mkdir(parents=True, exist_ok=True)
    lines = ["# Contextual object search on the pybullet shelf", ""]
    if not rows:
        return "\n".join(lines + ["No searches finished.", ""])
    r0 = rows[0]
    depths = sorted({int(r["depth"]) for r in rows})
    moves_budget = int(r0.get("max_moves", MAX_MOVES))
    n = len(select(rows, planner="move-only", depth=depths[0])) or len(rows)
    lines += [f"{n} scenes per planner and target depth: {r0['columns']} columns x "
              f"{r0['rows']} depth rows, {int(r0['objects']) + 1} objects (the target one of "
              f"them), target depth {', '.join(map(str, depths))}, categorizer "
              f"`{r0['categorizer']}`; the same scenes for every planner. Budget: "
              f"{moves_budget} moves.", ""]
    for depth in depths:
        at = [r for r in rows if int(r["depth"]) == depth]
        if len(depths) > 1:
            lines += [f"## Target depth {depth}", ""]
        lines += depth_tables(at, moves_budget, fmt_number, markdown_table)
    plot_moves(rows, out / "moves.png")
    lines += ["", "![moves](moves.png)", ""]
    return "\n".join(lines)


def depth_tables(rows: Sequence[dict[str, Any]], moves_budget: int, fmt_number: Any,
                 markdown_table: Any) -> list[str]:
    """The totals, paired t-tests and failure reasons of one target depth's searches."""
    lines = [markdown_table(
        ["planner", f"found within {moves_budget}", "moves mean (found)", "median", "std",
         "categorize actions", "objects categorized", "failed actions", "dropped/lost",
         "knocked over"],
        [[LABELS[t["planner"]], f"{t['within']}/{t['n']}", fmt_number(t["moves_mean"]),
          fmt_number(t["moves_median"], 1), fmt_number(t["moves_std"]),
          fmt_number(t["categorize_actions"]), fmt_number(t["categorized_objects"]),
          fmt_number(t["failed_actions"]), t["dropped"], t["knocked_over"]]
         for t in totals(rows)])]
    lines += ["", "Paired t-tests of moves (same scenes, those where both planners found the "
              "target):", ""]
    body = []
    for a, b in itertools.combinations(PLANNERS, 2):
        ra, rb = select(rows, planner=a), select(rows, planner=b)
        if not ra or not rb:
            continue
        t = paired(ra, rb)
        body.append([f"{LABELS[a]} vs {LABELS[b]}", t.n, fmt_number(t.mean_diff),
                     "-" if t.pvalue is None or t.pvalue != t.pvalue else f"{t.pvalue:.2g}"])
    lines.append(markdown_table(["A vs B", "n", "B minus A (moves)", "p"], body))
    fails = failure_counts(rows)
    if any(fails.values()):
        lines += ["", "Failed actions by reason (each is re-planned):", ""]
        reasons = sorted({k for d in fails.values() for k in d})
        lines.append(markdown_table(["planner", *reasons],
                                    [[LABELS[p], *[fails.get(p, {}).get(k, 0) for k in reasons]]
                                     for p in PLANNERS if p in fails]))
    return lines + [""]


def report(results: Results, out_dir: Path) -> str:
    """``searches.csv``, ``contextual_shelf.md`` and ``moves.png``, from the results alone."""
    from bt_clutter.experiments.stats import write_report

    return write_report(results, out_dir, rows_csv="searches.csv",
                        markdown="contextual_shelf.md", label="searches", tables=report_from_rows)


EXPERIMENT = Experiment("contextual-shelf", episode=episode, report=report, label="searches",
                        wall_clock=("wall_time_s", "planning_ms"))


def main(args: argparse.Namespace) -> int:
    n = 50 if args.searches is None else args.searches
    depth_noise = getattr(args, "shelf_depth_noise", "kinect")
    planners = [p for p in (args.planners or PLANNERS) if p in PLANNERS]
    depths = list(getattr(args, "depths", None) or [1])
    max_moves = getattr(args, "max_moves", None) or budget(args.rows)
    jobs = [s.job for s in searches(n, args.seed, args.columns, args.rows, args.shelf_objects,
                                    args.shelf_categorizer, planners, depth_noise=depth_noise,
                                    depths=depths, max_moves=max_moves)]
    out = Path(args.out if args.out != "out/contextual" else "out/contextual-shelf")
    config = {"world": "shelf", "searches": n, "columns": args.columns, "rows": args.rows,
              "objects": args.shelf_objects, "categorizer": args.shelf_categorizer,
              "seed": args.seed, "depth_noise": depth_noise, "depths": depths,
              "planners": planners, "max_moves": max_moves}
    return engine.main_from(args, EXPERIMENT, jobs, out, config,
                            "contextual_shelf.md, searches.csv and moves.png")
