"""Interactive object search on a shelf (thesis 3.4): ``bt-clutter experiment shelf``.

Every episode runs the shipped tree ``shelf_search.yaml`` on a generated shelf
(``objects`` besides the target, 3 to 8 by default, in the generator's 4 x 3 cells;
the target behind ``depth`` of them), through
the same runner as ``bt-clutter run``, with one of three policies on the same
scenes (paired):

* ``adaptive`` — Algorithm 1 with H0 = 1 (the horizon rises to 2 when no plan is
  worth a move);
* ``greedy`` — horizon 1, never raised: zero gain ends the search;
* ``random`` — one random valid move per iteration.

A success is the target seen (by perception, and in the ground truth) within
``--budget`` moves (default 10). The report gives success rates, moves to find,
planning time per iteration by horizon, and failures by reason (the stop reasons
and the primitives' failure reasons), next to the anchors: the thesis' PR2 (16 s
per planning iteration at H = 1, 60 s at H = 2, 4-6 objects) and LAX-RAY
(87.3 % of simulated episodes found with a 2-step lookahead)::

    bt-clutter experiment shelf --scenes 50 --workers 2 --out out/shelf

writes ``results.jsonl`` (one row per episode, kept by the engine), ``episodes.csv``,
``summary.csv``, ``shelf.md`` and ``shelf_success.png`` / ``shelf_moves.png``.
Seeds derive from ``--seed``, the setting and the scene index, so rows do not
depend on ``--workers``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments import engine, noise
from bt_clutter.experiments.engine import Experiment, Job
from bt_clutter.experiments.results import Results
from bt_clutter.experiments.stats import save_figure

POLICIES = ("adaptive", "greedy", "random")
TASKS = ("search", "fetch")
OBJECTS = (3, 4, 5, 6, 7, 8)
DEPTHS = (1, 2)
BUDGET = 10
MAX_HORIZON = 2
REASONS = ("unreachable", "collision", "slipped", "dropped", "blocked", "empty_grasp",
           "no_target", "timeout", "object_lost", "error")
REFUSED = ("unreachable", "collision", "blocked")  # failure reasons counted as refusals
ANCHORS = ("Anchors: the thesis' PR2 planned 16 s per iteration at H = 1 and 60 s at H = 2 "
           "for 4-6 objects (3.5); LAX-RAY's 2-step lookahead found an occluded shelf target "
           "in 87.3 % of simulated episodes.")


def _seed(*parts: int) -> int:
    return int(np.random.SeedSequence(list(parts)).generate_state(1)[0])


def make_jobs(objects: Sequence[int], depths: Sequence[int], scenes: int, policies: Sequence[str],
              seed: int, budget: int = BUDGET, k_t: int = 20_000, k_v: int = 50,
              tray: bool = True, depth_noise: str = noise.DEFAULT, task: str = "search",
              ) -> list[Job]:
    """One job per (objects, depth, scene, policy); the scene's seed is the policy's too.
    ``tray``: the planner may also remove objects to the holding tray (False: the
    thesis' pick / push only). ``depth_noise``: the camera's (world parameter).
    ``task``: ``search`` runs ``shelf_search``; ``fetch`` runs ``fetch`` (search, clear
    the grasp path, remove the target to the tray) with its own search settings: its
    include of the search has the adaptive planner and the defaults."""
    if task not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, got {task!r}")
    if task == "fetch" and list(policies) != ["adaptive"]:
        raise ValueError("--task fetch runs trees/fetch.yaml, whose search is the adaptive "
                         "planner: give --policies adaptive")
    jobs = []
    for n in objects:
        for d in depths:
            if n < d:
                continue
            for s in range(scenes):
                world_seed = _seed(seed, n, d, s)
                for policy in policies:
                    params: dict[str, Any] = (
                        {"max_moves": budget} if task == "fetch" else
                        {"planner": policy, "h0": 1, "max_horizon": MAX_HORIZON,
                         "max_moves": budget, "k_t": k_t, "k_v": k_v, "tray": tray})
                    jobs.append(Job(
                        f"n{n}-d{d}-s{s}-{policy}" + ("-fetch" if task == "fetch" else ""),
                        seed=_seed(seed, n, d, s, POLICIES.index(policy)),
                        tree="fetch" if task == "fetch" else "shelf_search",
                        scene={"n_objects": n, "target_depth": d, "seed": world_seed},
                        params=params,
                        world_params={"depth_noise": depth_noise},
                        labels={"objects": n, "depth": d, "scene": s, "policy": policy,
                                "world_seed": world_seed}))
    return jobs


def stop_reason(summary: dict[str, Any], budget: int) -> str:
    """``found``, or why the search stopped short."""
    if summary["status"] == "success":
        return "found"
    reason = str(summary["reason"])
    if reason.startswith("no progress after") or reason.startswith("moves is") or (
            "moves" in reason and str(budget) in reason):
        return "move budget spent"
    return reason or str(summary["status"])


def episode(job: Job) -> dict[str, Any]:
    """Run one search; a flat row (the engine adds the job's labels in front)."""
    from bt_clutter.runner import run_tree
    from bt_clutter.shipped import tree_path
    from bt_clutter.sim.shelf_scenes import generate_shelf_scene
    from bt_clutter.tasks.shelf import MOVE_SLOTS

    scene = generate_shelf_scene(**job.scene)
    summary = run_tree(tree_path(job.tree or "shelf_search"), scene=scene, seed=job.seed,
                       params=dict(job.params), pins=dict(job.pins),
                       world_params=dict(job.world_params))
    m = summary["metrics"]
    budget = int(job.params.get("max_moves", BUDGET))
    moves = (int(m.get("relocations", 0)) + int(m.get("pushes", 0)) + int(m.get("removals", 0))
             + int(m.get("replacements", 0)))
    why = stop_reason(summary, budget)
    found = bool(m.get("target_found")) and why == "found"
    fetch = job.tree == "fetch"
    if fetch:  # found: the search saw the target (perception), whatever came after
        found = bool(m.get("target_seen"))
    row: dict[str, Any] = {
        "status": "ok", "found": int(found), "perceived": int(why == "found"),
        "truth_found": int(bool(m.get("target_found"))), "stop_reason": why, "moves": moves,
        "relocations": int(m.get("relocations", 0)), "pushes": int(m.get("pushes", 0)),
        "removals": int(m.get("removals", 0)), "replacements": int(m.get("replacements", 0)),
        "planning_ms": float(m.get("planning_ms", 0.0)),
        "dropped": int(m.get("dropped_objects", 0)) + int(m.get("lost_objects", 0)),
        "knocked_over": int(m.get("knocked_over", 0)),
        "shelf_collisions": int(m.get("shelf_collisions", 0)),
        "slipped": int(m.get("slips", 0)),
        "sim_time_s": float(summary["sim_time_s"]),
        "real_time_factor": float(summary["real_time_factor"] or 0.0),
    }
    for h in range(1, MAX_HORIZON + 1):
        row[f"plans_h{h}"] = int(m.get(f"plans_h{h}", 0))
        row[f"planning_ms_h{h}"] = float(m.get(f"planning_ms_h{h}", 0.0))
        row[f"planning_steps_h{h}"] = int(m.get(f"planning_steps_h{h}", 0))
    failures: Counter[str] = Counter()
    for stats in summary["primitives"].values():
        failures.update(stats["failures"])
    for reason in REASONS:
        if reason != "slipped":
            row[f"fail_{reason}"] = int(failures.get(reason, 0))
    # Planned moves the robot refused before moving (its belief-side and IK checks) among
    # the primitive runs on planned moves: the planner-primitive disagreements.
    row["refused"] = sum(int(failures.get(r, 0)) for r in REFUSED)
    row["attempted"] = moves + sum(int(v) for v in failures.values())
    if fetch:
        executed = sum(int(summary["primitives"].get(slot, {}).get("executions", 0))
                       for slot in MOVE_SLOTS)
        row["fetched"] = int(m.get("target_fetched", 0))  # what the robot senses
        row["on_tray"] = int(bool(m.get("target_on_tray")))  # ground truth
        row["moves_after_found"] = (executed - int(m["moves_when_seen"])
                                    if found and "moves_when_seen" in m else None)
        # Of those, the clearing moves (the target's own removes not counted): up to the
        # step that found the path clear, or all of them when clearing stopped short.
        cleared_at = int(m.get("moves_when_clear", executed))
        row["clearing_moves_after_found"] = (cleared_at - int(m["moves_when_seen"])
                                             if found and "moves_when_seen" in m else None)
    return row


def _percent(value: float, digits: int = 1) -> str:
    from bt_clutter.experiments.stats import fmt_number

    return "n/a" if math.isnan(value) else fmt_number(100 * value, digits) + " %"


def _rate(rows: Sequence[dict[str, Any]], key: str = "found") -> float:
    return float(np.mean([r[key] for r in rows])) if rows else math.nan


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (policy, objects, depth): success, moves, planning time per iteration by horizon."""
    out = []
    keys = sorted({(r["policy"], r["objects"], r["depth"]) for r in rows},
                  key=lambda k: (POLICIES.index(k[0]), k[1], k[2]))
    for policy, n, d in keys:
        rs = [r for r in rows if (r["policy"], r["objects"], r["depth"]) == (policy, n, d)]
        found = [r for r in rs if r["found"]]
        entry: dict[str, Any] = {
            "policy": policy, "objects": n, "depth": d, "n": len(rs),
            "success": _rate(rs),
            "moves_to_find": float(np.mean([r["moves"] for r in found])) if found else math.nan,
            "moves": float(np.mean([r["moves"] for r in rs])),
            "rtf": float(np.median([r["real_time_factor"] for r in rs])),
        }
        for h in range(1, MAX_HORIZON + 1):
            steps = sum(r[f"planning_steps_h{h}"] for r in rs)
            entry[f"ms_per_iteration_h{h}"] = (sum(r[f"planning_ms_h{h}"] for r in rs) / steps
                                               if steps else math.nan)
            entry[f"plans_h{h}"] = float(np.mean([r[f"plans_h{h}"] for r in rs]))
        out.append(entry)
    return out


def plot(summary: Sequence[dict[str, Any]], out_dir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for key, ylabel, name in (("success", "found within the budget", "shelf_success.png"),
                              ("moves_to_find", "moves to find (found episodes)",
                               "shelf_moves.png")):
        fig, axes = plt.subplots(1, len(DEPTHS), figsize=(9, 3.5), sharey=True)
        for ax, d in zip(np.atleast_1d(axes), DEPTHS, strict=True):
            for policy, marker, style in zip(POLICIES, "os^", ("-", "--", ":"), strict=True):
                pts = [(s["objects"], s[key]) for s in summary
                       if s["policy"] == policy and s["depth"] == d]
                if pts:
                    xs, ys = zip(*pts, strict=True)
                    ax.plot(xs, ys, marker=marker, linestyle=style, label=policy, alpha=0.85)
                    ax.set_xticks(sorted({s["objects"] for s in summary}))
            ax.set_title(f"target behind {d} object{'s' if d > 1 else ''}")
            ax.set_xlabel("objects besides the target")
            ax.grid(alpha=0.3)
        np.atleast_1d(axes)[0].set_ylabel(ylabel)
        np.atleast_1d(axes)[0].legend()
        paths.append(save_figure(fig, out_dir / name, 110))
    return paths


def report(results: Results, out_dir: Path) -> str:
    """Tables and figures from the results file alone (``experiment report DIR`` redraws)."""
    from bt_clutter.experiments.stats import fmt_number, markdown_table, write_csv

    config = results.config
    rows = results.rows
    ok = results.finished
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(out_dir / "episodes.csv", rows)
    summary = summarise(ok)
    write_csv(out_dir / "summary.csv", summary)
    if summary:
        plot(summary, out_dir)
    task = config.get("task", "search")
    title = ("# Search, then fetch the target on a shelf (trees/fetch.yaml)" if task == "fetch"
             else "# Interactive object search on a shelf (thesis 3.4)")
    lines = [title, "",
             f"Seed {config.get('seed')}, {config.get('scenes')} scenes per setting, the same "
             f"scenes for every policy; budget {config.get('budget')} moves; k_t = "
             f"{config.get('k_t')}, k_v = {config.get('k_v')}; holding tray "
             f"{'on' if config.get('tray', True) else 'off (the thesis: pick / push only)'}; "
             f"depth noise {config.get('depth_noise', 'none')}; "
             f"{len(ok)} episodes. Planning "
             "times are this machine's wall clock (Python, shared cores).", "", ANCHORS, ""]
    if results.shortfall("episodes"):
        lines += [results.shortfall("episodes") + ".", ""]
    lines += ["## Success within the budget", ""]
    # Up to 6 objects the thesis' and the published figures; 7 and 8 fill the grid's cells.
    small = {p: [r for r in ok if r["policy"] == p and r["objects"] <= 6] for p in POLICIES}
    crowded = {p: [r for r in ok if r["policy"] == p and r["objects"] > 6] for p in POLICIES}
    lines.append(markdown_table(
        ["policy", "episodes (<= 6 objects)", "found", "episodes (7-8 objects)", "found",
         "all episodes", "found"],
        [[p, len(small[p]), _percent(_rate(small[p])), len(crowded[p]),
          _percent(_rate(crowded[p])), len([r for r in ok if r["policy"] == p]),
          _percent(_rate([r for r in ok if r["policy"] == p]))]
         for p in POLICIES if any(r["policy"] == p for r in ok)]))
    lines += ["", "## Per setting", ""]
    lines.append(markdown_table(
        ["policy", "objects", "depth", "n", "found", "moves to find", "moves",
         "ms / iteration H=1", "ms / iteration H=2", "plans H=2", "real time x"],
        [[s["policy"], s["objects"], s["depth"], s["n"], _percent(s["success"], 0),
          fmt_number(s["moves_to_find"]), fmt_number(s["moves"]),
          fmt_number(s["ms_per_iteration_h1"], 0), fmt_number(s["ms_per_iteration_h2"], 0),
          fmt_number(s["plans_h2"]), fmt_number(s["rtf"], 1)] for s in summary]))
    lines += ["", "## Why searches stopped, and failed primitive runs", ""]
    stops = Counter((r["policy"], r["stop_reason"]) for r in ok)
    lines.append(markdown_table(["policy", "stop reason", "episodes"],
                                [[p, why, c] for (p, why), c in sorted(stops.items())]))
    fail_cols = [f"fail_{k}" for k in REASONS if k != "slipped"]
    lines += [""]
    lines.append(markdown_table(
        ["policy", *[c[5:] for c in fail_cols], "slipped", "dropped objects", "knocked over",
         "shelf contacts"],
        [[p, *[sum(r[c] for r in ok if r["policy"] == p) for c in fail_cols],
          sum(r["slipped"] for r in ok if r["policy"] == p),
          sum(r["dropped"] for r in ok if r["policy"] == p),
          sum(r["knocked_over"] for r in ok if r["policy"] == p),
          sum(r["shelf_collisions"] for r in ok if r["policy"] == p)]
         for p in POLICIES if any(r["policy"] == p for r in ok)]))
    lines += ["", "Refused moves: primitive runs on planned moves that ended `unreachable`, "
              "`collision` or `blocked`, as a share of all primitive runs on planned moves.", ""]
    lines.append(markdown_table(
        ["policy", "primitive runs", "refused moves", "share"],
        [[p, sum(r.get("attempted", 0) for r in ok if r["policy"] == p),
          sum(r.get("refused", 0) for r in ok if r["policy"] == p),
          _percent(sum(r.get("refused", 0) for r in ok if r["policy"] == p)
                   / max(1, sum(r.get("attempted", 0) for r in ok if r["policy"] == p)))]
         for p in POLICIES if any(r["policy"] == p for r in ok)]))
    if any("on_tray" in r for r in ok):
        lines += ["", *fetch_section(ok)]
    lines += ["", "Failed primitive runs are counted per reason over all episodes (a failed "
              "move re-plans, so an episode may still find the target); `slipped` is a move "
              "whose object did not land where planned (seen in the next observation).", ""]
    markdown = "\n".join(lines) + "\n"
    (out_dir / "shelf.md").write_text(markdown, encoding="utf-8")
    return markdown


def fetch_section(rows: Sequence[dict[str, Any]]) -> list[str]:
    """``--task fetch``: of the searches that saw the target, how many put it on the tray
    (ground truth) and how many the robot sensed as fetched; the moves after the target
    was first seen (the clearing moves and the target's own remove); clean episodes."""
    from bt_clutter.experiments.stats import fmt_number, markdown_table

    seen = [r for r in rows if r["found"]]
    after = [r["moves_after_found"] for r in seen if r.get("moves_after_found") is not None]
    clearing = [r["clearing_moves_after_found"] for r in seen
                if r.get("clearing_moves_after_found") is not None]
    clean = [r for r in rows if not r["dropped"] and not r["knocked_over"]]
    return ["## Fetch after search", "",
            "Of the searches that saw the target: on the tray (ground truth), fetched (what "
            "the robot senses: the grasp width and the camera no longer seeing the target), "
            "and the moves after the target was first seen: all of them (clearing moves and "
            "the target's own remove), and the clearing moves only.", "",
            markdown_table(
                ["episodes", "target seen", "on the tray", "fetched (sensed)",
                 "moves after found (mean)", "clearing moves after found (mean)",
                 "nothing dropped or knocked over"],
                [[len(rows), len(seen),
                  f"{sum(r['on_tray'] for r in seen)} ({_percent(_rate(seen, 'on_tray'))})",
                  f"{sum(r['fetched'] for r in seen)} ({_percent(_rate(seen, 'fetched'))})",
                  fmt_number(float(np.mean(after)) if after else None),
                  fmt_number(float(np.mean(clearing)) if clearing else None),
                  f"{len(clean)} ({_percent(len(clean) / max(1, len(rows)))})"]])]


EXPERIMENT = Experiment("shelf", episode=episode, report=report,
                        wall_clock=("wall_time_s", "planning_ms", "planning_ms_h1",
                                    "planning_ms_h2", "real_time_factor"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--objects", type=int, nargs="+", default=list(OBJECTS),
                        help="objects besides the target (default 3 4 5 6 7 8)")
    parser.add_argument("--depths", type=int, nargs="+", default=list(DEPTHS),
                        help="objects in front of the target (default 1 2)")
    parser.add_argument("--scenes", type=int, default=50, help="scenes per setting (default 50)")
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), choices=POLICIES)
    parser.add_argument("--budget", type=int, default=BUDGET, help="moves before giving up")
    parser.add_argument("--k-t", type=int, default=20_000, help="target-pose samples")
    parser.add_argument("--k-v", type=int, default=50, help="destinations per object")
    parser.add_argument("--no-tray", dest="tray", action="store_false",
                        help="plan picks and pushes only, as the thesis (default: also "
                             "removes to the holding tray while it has a free slot)")
    parser.add_argument("--task", choices=TASKS, default="search",
                        help="search (trees/shelf_search.yaml) or fetch (trees/fetch.yaml: "
                             "search, clear the grasp path, remove the target to the tray; "
                             "with --policies adaptive)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="out/shelf", help="output directory")
    noise.add_argument(parser)
    engine.add_arguments(parser)


def main(args: argparse.Namespace) -> int:
    try:
        jobs = make_jobs(args.objects, args.depths, args.scenes, args.policies, args.seed,
                         args.budget, args.k_t, args.k_v, args.tray, args.depth_noise,
                         args.task)
    except ValueError as exc:
        print(f"bt-clutter experiment shelf: {exc}", file=sys.stderr)
        return 2
    config = {"task": args.task, "objects": args.objects, "depths": args.depths, "scenes": args.scenes,
              "policies": args.policies, "budget": args.budget, "k_t": args.k_t,
              "k_v": args.k_v, "tray": args.tray, "seed": args.seed,
              "depth_noise": args.depth_noise}
    return engine.main_from(args, EXPERIMENT, jobs, args.out, config,
                            "shelf.md, episodes.csv, summary.csv, shelf_*.png")
