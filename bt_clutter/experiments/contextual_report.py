"""The report of the chapter 4 experiments (:mod:`bt_clutter.experiments.contextual`): tables and figures.

Computed from result rows alone (one row per search, as
:func:`bt_clutter.experiments.contextual.episode` returns it), so
``bt-clutter experiment report DIR`` redraws them: moves per planner and
condition (Fig. 4.6 / 4.7), the paired t-tests of Table 4.1 next to the
thesis' p-values, the wrong-prior study, the loopy-BP fallbacks, and the
scaling study. :func:`report_from_rows` returns the Markdown and draws the
figures into the output directory.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments.contextual import (
    LABELS,
    PLANNERS,
    SCALING,
    STUDIES,
    THESIS_TABLE_4_1,
)
from bt_clutter.experiments.stats import save_figure

# --- summaries (from rows alone) ----------------------------------------------------


def _num(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in rows]


def select(rows: Sequence[dict[str, Any]], **where: Any) -> list[dict[str, Any]]:
    """The rows whose ``key`` equals each ``where`` value (compared as text: rows read
    back from JSON and CSV alike)."""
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
            moves = _num(select(rows, planner=p, **{key: v}), "moves")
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
    """p-values per planner pair and condition (depth 1-3, objects 14-16)."""
    out = []
    for a, b in itertools.combinations([p for p in present(rows) if p != "random"], 2):
        d: dict[str, Any] = {"pair": f"{LABELS[a]} & {LABELS[b]}", "a": a, "b": b}
        for key, values in (("depth", (1, 2, 3)), ("objects", (14, 15, 16))):
            for v in values:
                t = paired(select(rows, planner=a, **{key: v}), select(rows, planner=b, **{key: v}))
                d[f"{key}{v}_p"] = t.pvalue
                d[f"{key}{v}_diff"] = t.mean_diff
        t = paired(select(rows, planner=a), select(rows, planner=b))
        d["all_p"], d["all_diff"], d["n"] = t.pvalue, t.mean_diff, t.n
        out.append(d)
    return out


def planner_totals(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for p in present(rows):
        rs = select(rows, planner=p)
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
          "contextual-sc-per-action": "#ffbb78", "contextual-mc": "#2ca02c", "pomcp": "#d62728",
          "pomcp-10x": "#ff9896"}
MARKERS = {"random": "o", "move-only": "s", "contextual-sc": "D", "contextual-sc-per-action": "d",
           "contextual-mc": "^", "pomcp": "v", "pomcp-10x": "<"}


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
    n = max(len(select(rows, planner=p)) for p in present(rows))
    fig.suptitle(f"Fig. 4.6 reproduced: 4x5 grid, 5 categories, {n} searches per planner "
                 "(mean ± s.e.; random capped at its step limit)")
    return save_figure(fig, path, 110)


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
                data.append(_num(select(rows, planner=p, **{key: v}), "moves"))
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
    return save_figure(fig, path, 110)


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
        sel = [r for r in select(rs, planner=p) if r["index"] in idx]
        m = _num(sel, "moves")
        labels.append(f"{LABELS[p]}\n({ctx})" if p != "move-only" else LABELS[p])
        means.append(float(np.mean(m)) if m else math.nan)
        errs.append(float(np.std(m, ddof=1) / math.sqrt(len(m))) if len(m) > 1 else 0.0)
    ax.bar(range(len(means)), means, yerr=errs, capsize=3,
           color=["#1f77b4", "#ff7f0e", "#ffbb78", "#2ca02c", "#98df8a"])
    ax.set_xticks(range(len(means)), labels, fontsize=8)
    ax.set_ylabel("Average number of moves (± s.e.)")
    ax.set_title(f"Right vs wrong (swapped) prior, {len(idx)} worlds")
    return save_figure(fig, path, 110)


def scaling_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for r, c, _, _ in SCALING:
        for p in ("move-only", "contextual-sc", "contextual-mc"):
            rs = [x for x in select(rows, planner=p, study="scaling")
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
    return save_figure(fig, path, 110)


# --- report -----------------------------------------------------------------------


def pomcp_table(rows: Sequence[dict[str, Any]], reference: str = "contextual-mc"
                ) -> list[dict[str, Any]]:
    """Each POMCP row against ``reference`` on the same worlds: moves, found, decision time,
    and the paired t-test of moves (POMCP minus the reference)."""
    out = []
    ref = select(rows, planner=reference)
    for p in ("pomcp", "pomcp-10x"):
        rs = select(rows, planner=p)
        if not rs or not ref:
            continue
        idx = {r["index"] for r in rs}
        mine = [r for r in ref if r["index"] in idx]
        t = paired(mine, rs)
        sims = sorted({int(r.get("pomcp_simulations", 0)) for r in rs})
        row = {"planner": p, "n": len(rs), "simulations": sims,
               "reference_moves": float(np.mean(_num(mine, "moves"))),
               "reference_found": sum(int(r["found"]) for r in mine),
               "reference_decision_ms": float(np.mean(_num(mine, "decision_ms"))),
               "reference_max_ms": float(np.max(_num(mine, "max_decision_ms"))),
               "moves": float(np.mean(_num(rs, "moves"))),
               "moves_median": float(np.median(_num(rs, "moves"))),
               "found": sum(int(r["found"]) for r in rs),
               "decision_ms": float(np.mean(_num(rs, "decision_ms"))),
               "max_ms": float(np.max(_num(rs, "max_decision_ms"))),
               "categorize_actions": float(np.mean(_num(rs, "categorize_actions"))),
               "categorized_objects": float(np.mean(_num(rs, "categorized_objects"))),
               "diff": t.mean_diff, "p": t.pvalue}
        for d in (1, 2, 3):
            a = [r for r in select(mine, depth=d)]
            b = select(rs, depth=d)
            row[f"depth{d}"] = (float(np.mean(_num(a, "moves"))) if a else math.nan,
                                float(np.mean(_num(b, "moves"))) if b else math.nan)
        out.append(row)
    return out


def pomcp_section(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The POMDP peer against contextual-MC (Markdown lines; none without POMCP rows)."""
    from bt_clutter.experiments.stats import fmt_number, markdown_table

    tab = pomcp_table(rows)
    if not tab:
        return []
    lines = ["## POMCP (pomdp-py) vs Contextual-MC on the same worlds", "",
             "POMCP plans on Gibbs particles of the same prior with the same actions and "
             "observations (`bt_clutter/planners/pomcp.py`); its budget is a number of "
             "simulations per decision. Found: the target seen within the tree's step cap "
             "(`max_steps`). Decision time: the mean over a search's decisions, averaged "
             "over searches; max: the longest single decision. Paired t-test of moves per "
             "world (POMCP minus MC).", ""]
    lines.append(markdown_table(
        ["planner", "simulations / decision", "n", "found", "moves mean", "median",
         "MC moves", "MC found", "diff (POMCP - MC)", "p", "ms / decision", "max ms",
         "MC ms / decision", "MC max ms", "categorize actions", "objects categorized"],
        [[LABELS[t["planner"]], ", ".join(str(s) for s in t["simulations"]), t["n"],
          f"{t['found']}/{t['n']}", fmt_number(t["moves"]), fmt_number(t["moves_median"], 1),
          fmt_number(t["reference_moves"]), f"{t['reference_found']}/{t['n']}",
          fmt_number(t["diff"]), fmt_p(t["p"]), fmt_number(t["decision_ms"], 0),
          fmt_number(t["max_ms"], 0), fmt_number(t["reference_decision_ms"], 0),
          fmt_number(t["reference_max_ms"], 0), fmt_number(t["categorize_actions"]),
          fmt_number(t["categorized_objects"])] for t in tab]))
    lines += ["", "Mean moves by target depth (MC / POMCP):", ""]
    lines.append(markdown_table(
        ["planner", "depth 1", "depth 2", "depth 3"],
        [[LABELS[t["planner"]], *[f"{fmt_number(t[f'depth{d}'][0])} / "
                                  f"{fmt_number(t[f'depth{d}'][1])}" for d in (1, 2, 3)]]
         for t in tab]))
    lines.append("")
    return lines


def fmt_p(p: Any) -> str:
    """A p-value with two significant digits (tiny ones too, to compare with Table 4.1)."""
    if p is None or isinstance(p, str) or not math.isfinite(float(p)):
        return "n/a"
    return f"{float(p):.2g}"


def report_from_rows(rows: Sequence[dict[str, Any]], out: Path) -> str:
    """Tables and figures (drawn into ``out``) of every study present in ``rows``; the
    Markdown."""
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
        n = max(len(select(thesis, planner=p)) for p in present(thesis))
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
                [[d[key], max(d[f"{p}_n"] for p in present(thesis)),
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
        lines += pomcp_section(thesis)
    if prior:
        plot_prior(thesis, prior, out / "prior.png")
        idx = {r["index"] for r in prior}
        lines += [f"## Wrong prior: the groups swapped ({len(idx)} worlds)", "",
                  "Worlds sampled from the default context; the planner believes "
                  "`trees/contexts/swapped.yaml`.", ""]
        body = []
        mo = [r for r in select(thesis, planner="move-only") if r["index"] in idx]
        for p in ("contextual-sc", "contextual-mc"):
            right = [r for r in select(thesis, planner=p) if r["index"] in idx]
            wrong = select(prior, planner=p)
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
    return "\n".join(lines) + "\n"
