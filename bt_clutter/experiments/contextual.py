"""Thesis chapter 4 experiments (Fig. 4.6, 4.7, Table 4.1): ``bt-clutter experiment contextual``.

Every search runs the shipped tree ``contextual_search.yaml`` (Algorithm 2:
observe, decide by branch and horizon, categorize / relocate / remove / replace
through the primitive slots) on a contextual grid world sampled from the
co-occurrence MRF, through the same runner as ``bt-clutter run``.

    bt-clutter experiment contextual --workers 2 --out out/contextual

Three studies (``--study``):

* ``thesis`` — Fig. 4.6 / 4.7 / Table 4.1: a 4x5 grid, the default context's 5
  categories (``--context`` for another, e.g. ``thesis-levels``), 14-16 objects,
  target depth 1-3; ``--searches`` (210) searches per planner, search ``k`` with
  ``14 + k % 3`` objects and depth ``1 + (k // 3) % 3`` (70 per depth and per
  object count), every planner on the same worlds and targets. Both readings of
  contextual-SC run: ``contextual-sc`` (one categorization per search) and
  ``contextual-sc-per-action`` (one object per categorize action);
* ``prior`` — the contextual planners believing the wrong prior
  (``trees/contexts/swapped.yaml``) on the first ``--prior-searches`` of
  those worlds, against move-only and the right prior;
* ``scaling`` — moves and planning time from 4x5 to 6x8.

A :class:`Search` is one search; its engine job
(:mod:`bt_clutter.experiments.engine`: ``results.jsonl`` appended per search,
``--resume``, ``--backend ray``) carries the world's generator arguments as
data, and :func:`episode` is a pure function of it returning one flat row:
the world's seed derives from the experiment seed, the condition and the index
only, so every planner searches the same worlds and results do not depend on
``--workers`` or the backend. The report (tables, t-tests, figures) is computed
from the rows alone (:func:`report`; ``bt-clutter experiment report DIR``
redraws it). Output: ``results.jsonl``, ``searches.csv``, ``contextual.md`` and
``fig4_6.png``, ``fig4_7.png``, ``prior.png``, ``scaling.png``.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments import engine
from bt_clutter.experiments.backends import Backend
from bt_clutter.experiments.engine import ERROR, Experiment, Job, run_sweep
from bt_clutter.experiments.results import Results

PLANNERS = ("random", "move-only", "contextual-sc", "contextual-sc-per-action", "contextual-mc")
LABELS = {"random": "Random", "move-only": "Move-only", "contextual-sc": "Contextual-SC",
          "contextual-sc-per-action": "Contextual-SC per action", "contextual-mc": "Contextual-MC"}
# A planner's seed stream is its place in this list: planners added later go at the end, so
# the planners before keep their seeds (and their searches) from one version to the next.
SEED_ORDER = ("random", "move-only", "contextual-sc", "contextual-mc", "contextual-sc-per-action")
STUDIES = ("thesis", "prior", "scaling")
# Thesis Table 4.1: p-values of paired t-tests (depth 1, 2, 3; objects 14, 15, 16).
THESIS_TABLE_4_1 = {
    ("move-only", "contextual-sc"): (0.1, 1e-05, 0.17, 0.002, 1.7e-03, 0.03),
    ("move-only", "contextual-mc"): (7e-05, 8e-09, 3e-05, 3e-05, 5e-08, 0.04),
    ("contextual-sc", "contextual-mc"): (4e-05, 9e-06, 7e-05, 0.002, 1.7e-03, 0.03),
}
# Grids of the scaling study and the object counts their worlds are conditioned on: the
# range the default prior itself produces there (Gibbs, 6 chains each: 5x6 25-29,
# 6x7 37-39, 6x8 41-47 objects). A fully connected MRF packs a bigger grid denser with
# the same potentials; the prior is kept, so density grows from 3/4 to about 9/10.
SCALING = ((4, 5, 14, 16), (5, 6, 25, 28), (6, 7, 36, 39), (6, 8, 41, 46))
RANDOM_MAX_STEPS = 300  # the random baseline may wander; searches are capped


@dataclass(frozen=True)
class Search:
    """One search: which world (condition + index) and which planner, believing which prior."""

    index: int
    planner: str
    rows: int = 4
    cols: int = 5
    objects: int = 15
    objects_max: int = 0  # > objects: the world has objects..objects_max objects
    depth: int = 1
    seed: int = 0
    study: str = "thesis"
    world_context: str = "default"  # the prior the world is sampled from
    planner_context: str = "default"  # the prior the planner believes
    categorizer: str = "oracle"  # categorize slot: oracle | cloud
    threshold: float = 0.5
    max_horizon: int = 8
    target_outcome: bool = False
    max_categorized: int = 0  # > 0: override the planner's categorization limit
    max_steps: int = RANDOM_MAX_STEPS

    @property
    def world_seed(self) -> int:
        """The same world for every planner and prior (paired comparisons)."""
        ss = np.random.SeedSequence([self.seed, self.rows, self.cols, self.objects, self.depth,
                                     self.index, self.objects_max])
        return int(ss.generate_state(1)[0])

    @property
    def object_count(self) -> int | tuple[int, int]:
        return (self.objects, self.objects_max) if self.objects_max > self.objects \
            else self.objects

    @property
    def planner_seed(self) -> int:
        ss = np.random.SeedSequence([self.seed, 7, self.rows, self.cols, self.index,
                                     SEED_ORDER.index(self.planner)])
        return int(ss.generate_state(1)[0])

    @property
    def job(self) -> Job:
        """The engine's job: the tree's parameters, the world's generator arguments as data."""
        objects = list(self.object_count) if isinstance(self.object_count, tuple) \
            else self.object_count
        suffix = "" if self.planner_context == "default" else f"-{self.planner_context}"
        if self.world_context not in ("default", self.planner_context):
            suffix += f"-world-{self.world_context}"
        if self.max_categorized:
            suffix += f"-cat{self.max_categorized}"
        return Job(
            f"{self.study}-{self.rows}x{self.cols}-k{self.index}-{self.planner}{suffix}",
            seed=self.planner_seed, tree="contextual_search",
            scene={"context": self.world_context, "rows": self.rows, "cols": self.cols,
                   "objects": objects, "depth": self.depth, "seed": self.world_seed,
                   "categorizer": self.categorizer},
            params={"planner": self.planner, "context": self.planner_context,
                    "threshold": self.threshold, "max_horizon": self.max_horizon,
                    "target_outcome": self.target_outcome, "max_steps": self.max_steps,
                    "max_categorized": self.max_categorized},
            world_params={"context": self.world_context},
            labels={"study": self.study, "index": self.index, "planner": self.planner,
                    "rows": self.rows, "cols": self.cols, "objects": self.objects,
                    "depth": self.depth, "planner_context": self.planner_context,
                    "world_context": self.world_context,
                    "categorizer": self.categorizer, "max_categorized": self.max_categorized,
                    "world_seed": self.world_seed})


@lru_cache(maxsize=8)
def world_spec(context: str, rows: int, cols: int, objects: int | tuple[int, int], depth: int,
               seed: int) -> Any:
    """The Gibbs-sampled world of a search (cached: every planner searches it)."""
    from bt_clutter.cooccurrence.context_file import load_context
    from bt_clutter.sim.contextual_grid import sample_spec

    return sample_spec(load_context(context), rows, cols, objects=objects, depth=depth, seed=seed)


def _spec(job: Job) -> Any:
    g = job.scene
    objects = tuple(g["objects"]) if isinstance(g["objects"], list | tuple) else g["objects"]
    return world_spec(g["context"], g["rows"], g["cols"], objects, g["depth"], g["seed"])


def search_summary(job: Job, record: str | Path | None = None) -> dict[str, Any]:
    """Run ``contextual_search.yaml`` on the job's world; the run summary."""
    from bt_clutter.runner import run_tree
    from bt_clutter.shipped import tree_path

    slots = {"categorize": f"categorize.{job.scene['categorizer']}"}
    return run_tree(tree_path(job.tree or "contextual_search"), scene=_spec(job), seed=job.seed,
                    params=dict(job.params), world_params=dict(job.world_params),
                    primitives=slots, record=record)


def episode(job: Job) -> dict[str, Any]:
    """One search; a flat row (the engine puts the job's labels in front)."""
    summary = search_summary(job)
    m = summary["metrics"]
    return {
        "world_objects": m["objects"], "target_category": m["target_category"],
        "gibbs_sweeps": _spec(job).sweeps, "world_rejections": _spec(job).rejected,
        "status": summary["status"],
        "reason": summary["reason"], "found": int(bool(m["target_found"])),
        "moves": m["moves"], "relocations": m["relocations"], "removals": m["removals"],
        "replacements": m["replacements"], "categorize_actions": m.get("categorize_actions", 0),
        "categorized_objects": m.get("categorized_objects", 0),
        "decisions": m.get("decisions", 0), "lbp_solves": m.get("lbp_solves", 0),
        "lbp_nonconverged": m.get("lbp_nonconverged", 0), "lbp_retried": m.get("lbp_retried", 0),
        "lbp_gibbs": m.get("lbp_gibbs", 0),
        "horizon_raises": m.get("horizon_raises", 0),
        "branch_first": m.get("branch_first", 0), "branch_threshold": m.get("branch_threshold", 0),
        "branch_gain": m.get("branch_gain", 0), "branch_fallback": m.get("branch_fallback", 0),
        "planning_ms": m.get("planning_ms", 0.0), "max_decision_ms": m.get("max_decision_ms", 0.0),
        "decision_ms": m.get("planning_ms", 0.0) / max(1, m.get("decisions", 0)),
        "categorize_latency_s": m.get("categorize_latency_s", 0.0),
        "categorize_cost": m.get("categorize_cost", 0.0),
        "ticks": summary["ticks"], "sim_time_s": summary["sim_time_s"],
    }


def thesis_searches(n: int, seed: int, categorizer: str = "oracle", context: str = "default",
                    planners: Sequence[str] = PLANNERS) -> list[Search]:
    """Fig. 4.6/4.7's searches: ``n`` per planner over 14-16 objects and depth 1-3."""
    return [Search(k, p, objects=14 + k % 3, depth=1 + (k // 3) % 3, seed=seed,
                   categorizer=categorizer, world_context=context, planner_context=context)
            for k in range(n) for p in planners]


def prior_searches(n: int, seed: int) -> list[Search]:
    """The contextual planners with the swapped prior on the first ``n`` thesis worlds."""
    return [Search(k, p, objects=14 + k % 3, depth=1 + (k // 3) % 3, seed=seed, study="prior",
                   planner_context="swapped")
            for k in range(n) for p in ("contextual-sc", "contextual-mc")]


def scaling_searches(n: int, seed: int) -> list[Search]:
    return [Search(k, p, rows=r, cols=c, objects=lo, objects_max=hi, depth=2, seed=seed,
                   study="scaling")
            for (r, c, lo, hi) in SCALING for k in range(n)
            for p in ("move-only", "contextual-sc", "contextual-mc")]


def run_searches(searches: Sequence[Search], out_dir: str | Path, *,
                 backend: Backend | None = None, config: dict[str, Any] | None = None,
                 resume: bool = False, progress: bool = True) -> list[dict[str, Any]]:
    """Run the searches on the engine (default: one local worker), rows in order."""
    results = run_sweep(EXPERIMENT, [s.job for s in searches], out_dir,
                        config=config if config is not None else {"searches": len(searches)},
                        backend=backend, resume=resume, progress=progress)
    return results.rows


# --- summaries (from rows alone) ----------------------------------------------------


def _num(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in rows]


def _sel(rows: Sequence[dict[str, Any]], **where: Any) -> list[dict[str, Any]]:
    return [r for r in rows if all(str(r.get(k)) == str(v) for k, v in where.items())]


def present(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The planners ``rows`` hold, in the report's order."""
    have = {r["planner"] for r in rows}
    return [p for p in PLANNERS if p in have]


def by_condition(rows: Sequence[dict[str, Any]], key: str, values: Sequence[int]
                 ) -> list[dict[str, Any]]:
    """Mean / median / std of moves per planner for each value of ``key`` (depth, objects)."""
    out = []
    for v in values:
        d: dict[str, Any] = {key: v}
        for p in present(rows):
            moves = _num(_sel(rows, planner=p, **{key: v}), "moves")
            d[f"{p}_n"] = len(moves)
            d[f"{p}_mean"] = float(np.mean(moves)) if moves else math.nan
            d[f"{p}_median"] = float(np.median(moves)) if moves else math.nan
            d[f"{p}_std"] = float(np.std(moves, ddof=1)) if len(moves) > 1 else math.nan
        out.append(d)
    return out


def paired(rows_a: Sequence[dict[str, Any]], rows_b: Sequence[dict[str, Any]],
           metric: str = "moves") -> Any:
    """Paired t-test of two planners' searches, matched by world (index)."""
    from bt_clutter.experiments.stats import paired_ttest

    a = {r["index"]: r for r in rows_a}
    b = {r["index"]: r for r in rows_b}
    keys = sorted(k for k in a if k in b)
    return paired_ttest([a[k][metric] for k in keys], [b[k][metric] for k in keys])


def table_4_1(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """p-values per planner pair and condition (depth 1-3, objects 14-16); the random
    baseline is left out, as in the thesis."""
    out = []
    for a, b in itertools.combinations([p for p in present(rows) if p != "random"], 2):
        d: dict[str, Any] = {"pair": f"{LABELS[a]} & {LABELS[b]}", "a": a, "b": b}
        for key, values in (("depth", (1, 2, 3)), ("objects", (14, 15, 16))):
            for v in values:
                t = paired(_sel(rows, planner=a, **{key: v}), _sel(rows, planner=b, **{key: v}))
                d[f"{key}{v}_p"] = t.pvalue
                d[f"{key}{v}_diff"] = t.mean_diff
        t = paired(_sel(rows, planner=a), _sel(rows, planner=b))
        d["all_p"], d["all_diff"], d["n"] = t.pvalue, t.mean_diff, t.n
        out.append(d)
    return out


def planner_totals(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for p in present(rows):
        rs = _sel(rows, planner=p)
        if not rs:
            continue
        out.append({
            "planner": p, "n": len(rs), "found": sum(int(r["found"]) for r in rs),
            "moves_mean": float(np.mean(_num(rs, "moves"))),
            "moves_median": float(np.median(_num(rs, "moves"))),
            "categorize_actions": float(np.mean(_num(rs, "categorize_actions"))),
            "categorized_objects": float(np.mean(_num(rs, "categorized_objects"))),
            "removals": float(np.mean(_num(rs, "removals"))),
            "replacements": float(np.mean(_num(rs, "replacements"))),
            "threshold_branch": float(np.mean(_num(rs, "branch_threshold"))),
            "fallback_branch": float(np.mean(_num(rs, "branch_fallback"))),
            "horizon_raises": float(np.mean(_num(rs, "horizon_raises"))),
            "decision_ms": float(np.mean(_num(rs, "decision_ms"))),
            "max_decision_ms": float(np.max(_num(rs, "max_decision_ms"))),
            "latency_min": float(np.mean(_num(rs, "categorize_latency_s"))) / 60.0,
            "cost": float(np.mean(_num(rs, "categorize_cost"))),
            "lbp_nonconverged": sum(int(r.get("lbp_nonconverged", 0)) for r in rs),
            "lbp_retried": sum(int(r.get("lbp_retried", 0)) for r in rs),
            "lbp_gibbs": sum(int(r.get("lbp_gibbs", 0)) for r in rs),
            "lbp_solves": sum(int(r.get("lbp_solves", 0)) for r in rs),
        })
    return out


# --- figures ----------------------------------------------------------------------


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


COLORS = {"random": "#9467bd", "move-only": "#1f77b4", "contextual-sc": "#ff7f0e",
          "contextual-sc-per-action": "#ffbb78", "contextual-mc": "#2ca02c"}
MARKERS = {"random": "o", "move-only": "s", "contextual-sc": "D", "contextual-sc-per-action": "d",
           "contextual-mc": "^"}


def plot_fig_4_6(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, values, label in ((axes[0], "depth", (1, 2, 3), "Depth of target object"),
                                   (axes[1], "objects", (14, 15, 16), "Total number of objects")):
        table = by_condition(rows, key, values)
        for p in present(rows):
            marker = MARKERS[p]
            means = [d[f"{p}_mean"] for d in table]
            errs = [d[f"{p}_std"] / math.sqrt(max(1, d[f"{p}_n"])) for d in table]
            ax.errorbar(values, means, errs, marker=marker, capsize=3, label=LABELS[p],
                        color=COLORS[p])
        ax.set_xticks(values)
        ax.set_xlabel(label)
        ax.set_ylabel("Average number of moves (log scale)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend()
    axes[0].set_title("(a) by target depth")
    axes[1].set_title("(b) by number of objects")
    n = len(_sel(rows, planner="move-only"))
    fig.suptitle(f"Fig. 4.6 reproduced: 4x5 grid, 5 categories, {n} searches per planner "
                 "(mean ± s.e.; random capped at its step limit)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_fig_4_7(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    colors = COLORS
    for ax, key, values, label in ((axes[0], "depth", (1, 2, 3), "Depth of target object"),
                                   (axes[1], "objects", (14, 15, 16), "Number of objects")):
        data, pos, cols = [], [], []
        planners = present(rows)
        width = len(planners) + 1
        for i, v in enumerate(values):
            for j, p in enumerate(planners):
                data.append(_num(_sel(rows, planner=p, **{key: v}), "moves"))
                pos.append(i * width + j)
                cols.append(colors[p])
        box = ax.boxplot(data, positions=pos, widths=0.8, patch_artist=True, showfliers=True)
        for patch, c in zip(box["boxes"], cols, strict=True):
            patch.set_facecolor(c)
            patch.set_alpha(0.6)
        ax.set_xticks([i * width + (len(planners) - 1) / 2 for i in range(len(values))],
                      [str(v) for v in values])
        ax.set_xlabel(label)
        ax.set_ylabel("Number of moves")
        ax.set_yscale("symlog", linthresh=10)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3, axis="y")
    handles = [plt.Rectangle((0, 0), 1, 1, color=colors[p], alpha=0.6) for p in planners]
    axes[0].legend(handles, [LABELS[p] for p in planners], fontsize=8, loc="upper left")
    axes[0].set_title("(a) moves vs target depth")
    axes[1].set_title("(b) moves vs number of objects")
    fig.suptitle("Fig. 4.7 reproduced (log scale above 10 moves: the random baseline's tail)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_prior(rows: Sequence[dict[str, Any]], prior_rows: Sequence[dict[str, Any]],
               path: Path) -> Path:
    plt = _plt()
    idx = sorted({r["index"] for r in prior_rows})
    fig, ax = plt.subplots(figsize=(6, 3.8))
    series = [("move-only", "default", rows), ("contextual-sc", "default", rows),
              ("contextual-sc", "swapped", prior_rows), ("contextual-mc", "default", rows),
              ("contextual-mc", "swapped", prior_rows)]
    labels, means, errs = [], [], []
    for p, ctx, rs in series:
        sel = [r for r in _sel(rs, planner=p) if r["index"] in idx]
        m = _num(sel, "moves")
        labels.append(f"{LABELS[p]}\n({ctx})" if p != "move-only" else LABELS[p])
        means.append(float(np.mean(m)) if m else math.nan)
        errs.append(float(np.std(m, ddof=1) / math.sqrt(len(m))) if len(m) > 1 else 0.0)
    ax.bar(range(len(means)), means, yerr=errs, capsize=3,
           color=["#1f77b4", "#ff7f0e", "#ffbb78", "#2ca02c", "#98df8a"])
    ax.set_xticks(range(len(means)), labels, fontsize=8)
    ax.set_ylabel("Average number of moves (± s.e.)")
    ax.set_title(f"Right vs wrong (swapped) prior, {len(idx)} worlds")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def scaling_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for r, c, _, _ in SCALING:
        for p in ("move-only", "contextual-sc", "contextual-mc"):
            rs = [x for x in _sel(rows, planner=p, study="scaling")
                  if (int(x["rows"]), int(x["cols"])) == (r, c)]
            if not rs:
                continue
            out.append({"grid": f"{r}x{c}", "cells": r * c,
                        "objects": float(np.mean(_num(rs, "world_objects"))), "planner": p,
                        "n": len(rs), "found": sum(int(x["found"]) for x in rs),
                        "moves_mean": float(np.mean(_num(rs, "moves"))),
                        "moves_median": float(np.median(_num(rs, "moves"))),
                        "decision_ms": float(np.mean(_num(rs, "decision_ms"))),
                        "max_decision_ms": float(np.max(_num(rs, "max_decision_ms"))),
                        "planning_s": float(np.mean(_num(rs, "planning_ms"))) / 1000.0,
                        "lbp_solves": float(np.mean(_num(rs, "lbp_solves")))})
    return out


def plot_scaling(table: Sequence[dict[str, Any]], path: Path) -> Path:
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    for p, marker in (("move-only", "s"), ("contextual-sc", "D"), ("contextual-mc", "^")):
        ts = [t for t in table if t["planner"] == p]
        cells = [t["cells"] for t in ts]
        a.plot(cells, [t["moves_mean"] for t in ts], marker=marker, label=LABELS[p])
        if p != "move-only":
            b.plot(cells, [t["decision_ms"] for t in ts], marker=marker, label=LABELS[p])
    grids = sorted({(t["cells"], t["grid"]) for t in table})
    for ax in (a, b):
        ax.set_xticks([g[0] for g in grids], [g[1] for g in grids])
        ax.set_xlabel("Grid (target depth 2)")
        ax.grid(alpha=0.3)
        ax.legend()
    a.set_ylabel("Average number of moves")
    b.set_ylabel("Mean time per decision (ms)")
    b.set_yscale("log")
    fig.suptitle("Scaling from 4x5 to 6x8")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# --- report -----------------------------------------------------------------------


def fmt_p(p: Any) -> str:
    """A p-value with two significant digits (tiny ones too, to compare with Table 4.1)."""
    if p is None or isinstance(p, str) or not math.isfinite(float(p)):
        return "n/a"
    return f"{float(p):.2g}"


def report_from_rows(rows: Sequence[dict[str, Any]], out: Path) -> str:
    """Tables and figures of every study present in ``rows``; returns the Markdown."""
    from bt_clutter.experiments.stats import fmt_number, markdown_table

    out.mkdir(parents=True, exist_ok=True)
    thesis = [r for r in rows if r["study"] == "thesis"]
    prior = [r for r in rows if r["study"] == "prior"]
    scaling = [r for r in rows if r["study"] == "scaling"]
    lines = ["# Contextual object search — thesis chapter 4 experiments", ""]
    spent = {st: sum(float(r.get("wall_time_s", 0.0)) for r in rows if r["study"] == st)
             for st in STUDIES if any(r["study"] == st for r in rows)}
    lines += ["Episode time per study, summed over the searches (" + ", ".join(
        f"{k}: {v:.0f} s" for k, v in spent.items()) + "; a shared machine's wall clock).", ""]
    if thesis:
        plot_fig_4_6(thesis, out / "fig4_6.png")
        plot_fig_4_7(thesis, out / "fig4_7.png")
        n = len(_sel(thesis, planner="move-only"))
        contexts = sorted({str(r.get("world_context", "default")) for r in thesis})
        lines += [f"## Fig. 4.6 / 4.7: {n} searches per planner, 4x5 grid, 14-16 objects, "
                  f"context {', '.join(contexts)}", "",
                  "Moves until the target is visible (relocate + remove + replace), mean / "
                  "median per condition:", ""]
        for key, values, name in (("depth", (1, 2, 3), "target depth"),
                                  ("objects", (14, 15, 16), "objects")):
            tab = by_condition(thesis, key, values)
            lines.append(markdown_table(
                [name, "n", *[LABELS[p] for p in present(thesis)]],
                [[d[key], d["move-only_n"],
                  *[f"{fmt_number(d[f'{p}_mean'])} / {fmt_number(d[f'{p}_median'], 1)}"
                    for p in present(thesis)]] for d in tab]))
            lines.append("")
        tot = planner_totals(thesis)
        lines.append(markdown_table(
            ["planner", "found", "moves mean", "median", "categorize actions",
             "objects categorized", "removals", "threshold branch", "fallbacks",
             "horizon raises", "ms / decision", "max ms"],
            [[LABELS[t["planner"]], f"{t['found']}/{t['n']}", fmt_number(t["moves_mean"]),
              fmt_number(t["moves_median"], 1), fmt_number(t["categorize_actions"]),
              fmt_number(t["categorized_objects"]), fmt_number(t["removals"]),
              fmt_number(t["threshold_branch"]), fmt_number(t["fallback_branch"]),
              fmt_number(t["horizon_raises"]), fmt_number(t["decision_ms"], 0),
              fmt_number(t["max_decision_ms"], 0)] for t in tot]))
        lines.append("")
        lines += ["Loopy BP fallbacks (``docs/contextual-accuracy.md``): solves whose LBP did "
                  "not converge, of all solves; then solved by a damped retry / by Gibbs. No "
                  "decision is made on a non-converged belief.", ""]
        lines.append(markdown_table(
            ["planner", "LBP solves", "not converged", "damped retry", "Gibbs"],
            [[LABELS[t["planner"]], t["lbp_solves"], t["lbp_nonconverged"], t["lbp_retried"],
              t["lbp_gibbs"]] for t in tot]))
        lines.append("")
        if any(r["categorizer"] == "cloud" for r in thesis):
            lines.append(markdown_table(
                ["planner", "categorizer latency per search (min)", "fees per search ($)"],
                [[LABELS[t["planner"]], fmt_number(t["latency_min"]), fmt_number(t["cost"])]
                 for t in tot]))
            lines.append("")
        lines += ["## Table 4.1: paired t-tests (p-values; ours / thesis)", ""]
        tab41 = table_4_1(thesis)
        heads = ["pair", "depth 1", "depth 2", "depth 3", "14 objects", "15 objects",
                 "16 objects", "all"]
        conds = ["depth1", "depth2", "depth3", "objects14", "objects15", "objects16"]
        body = []
        for d in tab41:
            th = THESIS_TABLE_4_1.get((d["a"], d["b"]))
            cells = [f"{fmt_p(d[c + '_p'])} / {th[i]:g}" if th else fmt_p(d[c + "_p"])
                     for i, c in enumerate(conds)]
            body.append([d["pair"], *cells, fmt_p(d["all_p"])])
        lines.append(markdown_table(heads, body))
        lines += ["", "Mean difference in moves (second planner minus first):", ""]
        lines.append(markdown_table(heads, [[d["pair"], *[fmt_number(d[c + "_diff"])
                                                         for c in conds],
                                             fmt_number(d["all_diff"])] for d in tab41]))
        lines += ["", "![Fig 4.6](fig4_6.png)", "", "![Fig 4.7](fig4_7.png)", ""]
    if prior:
        plot_prior(thesis, prior, out / "prior.png")
        idx = {r["index"] for r in prior}
        lines += [f"## Wrong prior: the groups swapped ({len(idx)} worlds)", "",
                  "Worlds sampled from the default context; the planner believes "
                  "`trees/contexts/swapped.yaml`.", ""]
        body = []
        mo = [r for r in _sel(thesis, planner="move-only") if r["index"] in idx]
        for p in ("contextual-sc", "contextual-mc"):
            right = [r for r in _sel(thesis, planner=p) if r["index"] in idx]
            wrong = _sel(prior, planner=p)
            t_mo = paired(mo, wrong)
            t_right = paired(right, wrong)
            body.append([LABELS[p], fmt_number(float(np.mean(_num(right, "moves")))),
                         fmt_number(float(np.mean(_num(wrong, "moves")))),
                         fmt_number(float(np.mean(_num(mo, "moves")))),
                         fmt_p(t_right.pvalue), fmt_p(t_mo.pvalue)])
        lines.append(markdown_table(["planner", "moves, right prior", "moves, swapped prior",
                                     "move-only", "p right vs swapped", "p move-only vs swapped"],
                                    body))
        lines += ["", "![prior](prior.png)", ""]
    if scaling:
        table = scaling_table(scaling)
        plot_scaling(table, out / "scaling.png")
        lines += ["## Scaling from 4x5 to 6x8 (target depth 2)", "",
                  "The same prior on every grid; worlds conditioned on the object counts it "
                  "produces there (a fully connected MRF packs bigger grids denser).", ""]
        lines.append(markdown_table(
            ["grid", "objects", "planner", "n", "found", "moves mean", "median",
             "ms / decision", "max ms", "planning s / search", "LBP solves / search"],
            [[t["grid"], fmt_number(t["objects"], 1), LABELS[t["planner"]], t["n"], t["found"],
              fmt_number(t["moves_mean"]), fmt_number(t["moves_median"], 1),
              fmt_number(t["decision_ms"], 0), fmt_number(t["max_decision_ms"], 0),
              fmt_number(t["planning_s"]), fmt_number(t["lbp_solves"], 0)] for t in table]))
        lines += ["", "![scaling](scaling.png)", ""]
    text = "\n".join(lines) + "\n"
    (out / "contextual.md").write_text(text, encoding="utf-8")
    return text


def report(results: Results, out_dir: Path) -> str:
    """``searches.csv``, ``contextual.md`` and the figures, from the results file alone."""
    from bt_clutter.experiments.stats import write_csv

    rows = results.rows
    write_csv(out_dir / "searches.csv", rows)
    ok = [r for r in rows if r.get("status") != ERROR]
    text = report_from_rows(ok, out_dir)
    missing = len(results.header.jobs) - len(ok)
    if missing:
        note = (f"{missing} of {len(results.header.jobs)} searches are missing or failed "
                "(see results.jsonl); the tables use the rest.\n\n")
        text = text.replace("\n\n", "\n\n" + note, 1)
        (out_dir / "contextual.md").write_text(text, encoding="utf-8")
    return text


EXPERIMENT = Experiment("contextual", episode=episode, report=report, label="searches",
                        wall_clock=("wall_time_s", "planning_ms", "max_decision_ms",
                                    "decision_ms"))


def study_searches(study: str, args: argparse.Namespace) -> list[Search]:
    if study == "thesis":
        return thesis_searches(args.searches, args.seed, args.categorizer, args.context,
                               args.planners or PLANNERS)
    if study == "prior":
        return prior_searches(min(args.prior_searches, args.searches), args.seed)
    return scaling_searches(args.scaling_searches, args.seed)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="contextual_grid", choices=("contextual_grid", "shelf"),
                        help="contextual_grid (the thesis' grids, default) or shelf (the same "
                        "tree on the pybullet shelf: bt_clutter.experiments.contextual_shelf)")
    parser.add_argument("--columns", type=int, default=4, help="shelf: MRF columns (default 4)")
    parser.add_argument("--rows", type=int, default=2, help="shelf: MRF depth rows (default 2)")
    parser.add_argument("--shelf-objects", type=int, default=5,
                        help="shelf: objects besides the target (default 5)")
    parser.add_argument("--shelf-categorizer", default="shelf", choices=("shelf", "oracle"),
                        help="shelf: the categorize slot, shelf.categorize (perception, "
                        "default) or categorize.oracle")
    parser.add_argument("--study", default="all", choices=(*STUDIES, "all"),
                        help="which study to run (default: all; prior includes thesis)")
    parser.add_argument("--context", default="default",
                        help="thesis study: the context worlds are sampled from and planners "
                        "believe (default; thesis-levels: 4 / 1 / 0.25)")
    parser.add_argument("--planners", nargs="+", default=None, choices=PLANNERS,
                        help="thesis study: only these planners (default: all)")
    parser.add_argument("--searches", type=int, default=None,
                        help="searches per planner in the thesis study (default 210; shelf: "
                        "scenes per planner, default 50)")
    parser.add_argument("--prior-searches", type=int, default=105,
                        help="worlds of the wrong-prior study (default 105)")
    parser.add_argument("--scaling-searches", type=int, default=20,
                        help="searches per planner and grid in the scaling study (default 20)")
    parser.add_argument("--categorizer", default="oracle", choices=("oracle", "cloud"),
                        help="the categorize slot in the thesis study (default oracle)")
    parser.add_argument("--seed", type=int, default=0, help="base seed of every world")
    parser.add_argument("--out", default="out/contextual", help="output directory")
    engine.add_arguments(parser)


def main(args: argparse.Namespace) -> int:
    if args.world == "shelf":
        from bt_clutter.experiments import contextual_shelf

        return contextual_shelf.main(args)
    if args.searches is None:
        args.searches = 210
    studies = list(STUDIES) if args.study == "all" else [args.study]
    if "prior" in studies and "thesis" not in studies:
        studies.insert(0, "thesis")  # these studies are compared with the thesis rows
    searches = [s for study in studies for s in study_searches(study, args)]
    out = Path(args.out)
    config = {"studies": studies, "searches": args.searches,
              "prior_searches": args.prior_searches, "scaling_searches": args.scaling_searches,
              "categorizer": args.categorizer, "seed": args.seed, "context": args.context}
    try:
        results = engine.sweep_from(args, EXPERIMENT, [s.job for s in searches], out, config)
    except ValueError as exc:  # an unresumable results file, a missing backend
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(report(results, out))
    print(f"wrote {out}/results.jsonl, contextual.md, searches.csv and figures", file=sys.stderr)
    return 1 if results.errors else 0


if __name__ == "__main__":  # pragma: no cover
    ap = argparse.ArgumentParser(description="Thesis chapter 4 experiments")
    add_arguments(ap)
    raise SystemExit(main(ap.parse_args()))
