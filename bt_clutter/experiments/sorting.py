"""Chapter 2 experiment: naive, thesis and efficient sorting over clutter densities.

The thesis (section 2.6, Table 2.1, Figs. 2.16-2.18) sorts 18 Duplo bricks at
three occupancy densities (276.5, 526.3, 857.1 bricks/m²), 5 trials per
approach and scene, and compares failures, correctly sorted bricks and
manipulations with paired t-tests. This module does the same in simulation:

* one scene per (density, trial), generated once from a seed derived from the
  base seed, and run by *every* approach (so the t-tests are paired, between
  every two approaches); piling grows with density (:func:`piled_for`);
  ``--pathological`` runs the tightly packed, level-topped scene of Fig. 2.19
  instead (Table 2.2, the thesis' figures alongside);
* one job per (density, trial, approach) on the experiment engine
  (:mod:`bt_clutter.experiments.engine`): each run goes through
  ``bt_clutter.runner.run_tree`` (injectable as ``run`` for tests) on local
  worker processes or Ray, and its row is appended to ``results.jsonl`` as it
  finishes (``--resume`` continues a stopped sweep);
* :func:`report` computes everything else from that file alone:
  ``runs.csv`` (one row per run), ``summary.csv`` and ``summary.md`` (Table 2.1
  layout plus t-tests), ``ttests.csv`` and PNG figures like Fig. 2.16/2.18;
  one scene file per generated scene is under ``scenes/``.

    bt-clutter experiment sorting --workers 2 --out out/sorting
    bt-clutter experiment sorting --pathological --trials 5 --out out/pathological
    bt-clutter experiment report out/sorting        # redraw without rerunning

Python: ``run_experiment(trials=2, densities=(526.3,))`` returns a :class:`Result`.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments import engine, noise, stats
from bt_clutter.experiments.backends import Backend, LocalBackend
from bt_clutter.experiments.engine import ERROR, Experiment, Job, run_sweep
from bt_clutter.experiments.results import Results
from bt_clutter.seeds import parse_pins

# Shipped trees by name (bt_clutter.shipped): they work from any directory.
# naive: pick everything; thesis: the published manipulation-aided tree (Fig. 2.4);
# efficient: picks every pickable brick, perturbs only where nothing is pickable.
DEFAULT_TREES: dict[str, str] = {"naive": "naive_sort", "thesis": "sort_thesis",
                                 "efficient": "sort"}
DENSITIES = (276.5, 526.3, 857.1)
DEFAULT_TRIALS = 10
# The density column of a pathological sweep (one scene kind, not a density).
PATHOLOGICAL = 0.0
# Thesis Table 2.2 (Fig. 2.19, one run each; "ours" is the manipulation-aided tree,
# here `thesis`): empty, double, lost, failures, sorted of 18, manipulations. The
# table prints 34 failures for the naive method; the text says 18 (17 empty grasps,
# 1 lost object), which its own columns add up to.
THESIS_TABLE_2_2 = {"naive": (17, 0, 1, 18, 17, 34), "thesis": (1, 0, 0, 1, 18, 29)}

# Keys of the run summary's "metrics" dict (bt_clutter.runner).
METRICS = ("objects", "sorted_correctly", "empty_grasps", "double_grasps", "lost_objects",
           "failures", "manipulations", "pickup_attempts", "spreads", "tumbles", "sim_time_s",
           "wall_time_s", "occupancy_density", "sim_time_per_sorted_brick")
# Per-run ratios the thesis reports (Fig. 2.16, 2.18, section 2.6 text).
DERIVED = ("pct_sorted", "pct_failures", "pickups_per_object", "manipulations_per_sorted",
           "spreads_per_object", "tumbles_per_object")
TESTED = ("failures", "sorted_correctly", "manipulations", "manipulations_per_sorted")

# Table 2.1 columns: (row key, header, decimals)
TABLE_COLUMNS = (
    ("empty_grasps", "Empty grasps", 1),
    ("double_grasps", "Double grasps", 1),
    ("lost_objects", "Lost objects", 1),
    ("failures", "Failures", 1),
    ("sorted_correctly", "Sorted correctly", 1),
    ("pct_sorted", "% sorted", 1),
    ("manipulations", "Manipulations", 1),
    ("manipulations_per_sorted", "Manipulations / sorted brick", 2),
    ("pickups_per_object", "Pickups / object", 2),
    ("spreads", "Spreads", 1),
    ("tumbles", "Tumbles", 1),
    ("sim_time_s", "Sim time (s)", 0),
    ("sim_time_per_sorted_brick", "Sim time / sorted brick (s)", 1),
)
# Figures: (row key, title, y label)
FIGURES = (
    ("pct_failures", "Failures (% of objects)", "%"),
    ("pct_sorted", "Successfully sorted (% of objects)", "%"),
    ("pickups_per_object", "Pickup attempts per object (ideal = 1)", "attempts / object"),
    ("sim_time_s", "Time taken (simulated)", "s"),
    ("manipulations_per_sorted", "Manipulations per sorted brick", "manipulations / brick"),
    ("spreads_per_object", "Spreads per object", "spreads / object"),
    ("tumbles_per_object", "Tumbles per object", "tumbles / object"),
)

RunFn = Callable[..., dict[str, Any]]


def default_run(tree_path: str, **kwargs: Any) -> dict[str, Any]:
    """``bt_clutter.runner.run_tree``, imported when first used (picklable)."""
    from bt_clutter.runner import run_tree

    return run_tree(tree_path, **kwargs)


def piled_for(density: float) -> int:
    """Bricks asked to be piled at ``density``: none in sparse scenes, more as it grows
    (the generator piles more by itself when the table area cannot hold the rest)."""
    if density < 400.0:
        return 0
    if density < 700.0:
        return 2
    return 4


def scene_seed(base_seed: int, density_index: int, trial: int) -> int:
    """Seed of the scene for one (density, trial), derived from the base seed."""
    return int(np.random.SeedSequence([base_seed, density_index, trial]).generate_state(1)[0])


@dataclass
class Result:
    """What :func:`run_experiment` produced (rows also written to ``out_dir``)."""

    runs: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    ttests: list[dict[str, Any]]
    markdown: str
    files: dict[str, Path] = field(default_factory=dict)


def _ratio(num: Any, den: Any, scale: float = 1.0) -> float:
    try:
        n, d = float(num), float(den)
    except (TypeError, ValueError):
        return math.nan
    return scale * n / d if d > 0 else math.nan


def derive(row: dict[str, Any]) -> dict[str, Any]:
    """Add the :data:`DERIVED` ratios to a run row (NaN when undefined)."""
    row["pct_sorted"] = _ratio(row.get("sorted_correctly"), row.get("objects"), 100.0)
    row["pct_failures"] = _ratio(row.get("failures"), row.get("objects"), 100.0)
    row["pickups_per_object"] = _ratio(row.get("pickup_attempts"), row.get("objects"))
    row["manipulations_per_sorted"] = _ratio(row.get("manipulations"), row.get("sorted_correctly"))
    row["spreads_per_object"] = _ratio(row.get("spreads"), row.get("objects"))
    row["tumbles_per_object"] = _ratio(row.get("tumbles"), row.get("objects"))
    return row


# --------------------------------------------------------------------------- jobs


def episode(job: Job, run: RunFn | None = None) -> dict[str, Any]:
    """Run one approach's tree on one scene; the run summary flattened into a row.
    ``run`` stands in for :func:`default_run` in tests (module-level, so picklable)."""
    if job.tree is None:
        raise ValueError(f"sorting job {job.id} names no tree")
    summary = (run or default_run)(job.tree, scene=list(job.scene), seed=job.seed,
                                   params=dict(job.params), max_ticks=job.max_ticks,
                                   pins=dict(job.pins), world_params=dict(job.world_params))
    row: dict[str, Any] = {"status": summary.get("status"), "reason": summary.get("reason", ""),
                           "ticks": summary.get("ticks")}
    metrics = summary.get("metrics") or {}
    for key in METRICS:
        row[key] = metrics.get(key)
    return row


def density_label(density: float) -> str:
    """How a density shows in tables and figures (a pathological sweep has none)."""
    return "pathological" if density == PATHOLOGICAL else f"{density:g}"


def _scene(density: float, n_bricks: int, s: int) -> tuple[list[Any], str]:
    """The bricks of one trial's scene and the generator call that made them."""
    from bt_clutter.sim import scenes

    if density == PATHOLOGICAL:
        return (scenes.pathological_scene(n_bricks=n_bricks, seed=s),
                f"pathological_scene(n_bricks={n_bricks}, seed={s})")
    piled = min(piled_for(density), n_bricks - 2)
    return (scenes.generate_scene(n_bricks=n_bricks, density=density, piled=piled, seed=s),
            f"generate_scene(n_bricks={n_bricks}, density={density}, piled={piled}, seed={s})")


def make_jobs(trees: Mapping[str, str], densities: Sequence[float], n_bricks: int, trials: int,
              seed: int, sort_by: str, max_ticks: int | None, out_dir: Path,
              depth_noise: str = noise.DEFAULT) -> list[Job]:
    """One job per (density, trial, approach); every approach gets the same scene, which
    is also written to ``out_dir/scenes/`` (the row's ``scene`` is relative to ``out_dir``).
    A density of :data:`PATHOLOGICAL` stands for the packed scene of Fig. 2.19. Every run
    sees through the camera's ``depth_noise`` (its noise drawn from the run's seed)."""
    from bt_clutter.sim import scene_geometry
    from bt_clutter.sim.scene_file import Scene, scene_to_yaml

    jobs: list[Job] = []
    scene_dir = out_dir / "scenes"
    scene_dir.mkdir(parents=True, exist_ok=True)
    for di, density in enumerate(densities):
        for trial in range(trials):
            s = scene_seed(seed, di, trial)
            bricks, made_by = _scene(density, n_bricks, s)
            name = ("pathological" if density == PATHOLOGICAL else f"d{density:g}") + f"-t{trial}"
            path = scene_dir / f"{name}.yaml"
            path.write_text(f"# {made_by}\n" + scene_to_yaml(Scene(bricks, sort_by=sort_by,
                                                                    name=name)),
                            encoding="utf-8")
            labels = {"seed": s,
                      "scene": str(path.relative_to(out_dir)),
                      "scene_density": scene_geometry.occupancy_density(bricks),
                      "piled": scene_geometry.piled_count(bricks)}
            for approach, tree in trees.items():
                jobs.append(Job(f"{name}-{approach}", seed=s, tree=tree, scene=tuple(bricks),
                                params={"sort_by": sort_by}, max_ticks=max_ticks,
                                world_params={"depth_noise": depth_noise},
                                labels={"density": density, "trial": trial,
                                        "approach": approach, "tree": tree, **labels}))
    return jobs


def _markdown(summary: list[dict[str, Any]], ttests: list[dict[str, Any]],
              approaches: Sequence[str], header: str, n_bricks: int) -> str:
    heads = ["Density (bricks/m²)", "Approach", "Runs"] + [
        f"{h} (of {n_bricks})" if k == "sorted_correctly" else h for k, h, _ in TABLE_COLUMNS]
    body = []
    for g in summary:
        runs = f"{g['n_ok']}" + (f" ({g['n_errors']} failed)" if g["n_errors"] else "")
        body.append([density_label(g["density"]), g["approach"], runs] + [
            stats.fmt_mean_std(g[f"{k}_mean"], g[f"{k}_std"], d) for k, _, d in TABLE_COLUMNS])
    parts = [header, "", "## Results (mean ± std over trials)", "",
             stats.markdown_table(heads, body, ["r", "l", "r"] + ["r"] * len(TABLE_COLUMNS))]
    for a, b in combinations(approaches, 2):
        pair = [t for t in ttests if t["pair"] == f"{a} vs {b}"]
        if not pair:
            continue
        theads = ["Density (bricks/m²)", "Metric", f"mean {a}", f"mean {b}", "pairs", "t", "p"]
        tbody = [[density_label(t["density"]), t["metric"], stats.fmt_number(t[f"mean_{a}"]),
                  stats.fmt_number(t[f"mean_{b}"]), t["n"], stats.fmt_number(t["t"], 3),
                  stats.fmt_p(t["p"])] for t in pair]
        parts += ["", f"## Paired t-tests ({a} vs {b}, paired by scene)", "",
                  stats.markdown_table(theads, tbody, ["r", "l", "r", "r", "r", "r", "r"])]
    if ttests:
        parts += ["", "n/a: undefined (the paired differences have zero variance, or fewer "
                      "than 2 pairs)."]
    if any(g["density"] == PATHOLOGICAL for g in summary):
        rows = [[a, *THESIS_TABLE_2_2[a]] for a in approaches if a in THESIS_TABLE_2_2]
        parts += ["", "## Thesis Table 2.2 (Fig. 2.19, PR2, one run each)", "",
                  stats.markdown_table(["Approach", "Empty grasps", "Double grasps",
                                        "Lost objects", "Failures", "Sorted correctly (of 18)",
                                        "Manipulations"], rows, ["l"] + ["r"] * 6),
                  "", "The thesis' table prints 34 failures for the naive method; its text "
                      "and its own columns give 18."]
    return "\n".join(parts) + "\n"


def _figures(summary: list[dict[str, Any]], approaches: Sequence[str], densities: Sequence[float],
             out_dir: Path) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files: dict[str, Path] = {}
    by = {(g["density"], g["approach"]): g for g in summary}
    x = np.arange(len(densities))
    width = 0.8 / max(1, len(approaches))

    def draw(ax: Any, key: str, title: str, ylabel: str) -> None:
        for k, approach in enumerate(approaches):
            means = [by.get((d, approach), {}).get(f"{key}_mean", math.nan) for d in densities]
            stds = [by.get((d, approach), {}).get(f"{key}_std", math.nan) for d in densities]
            means = [0.0 if not math.isfinite(m) else m for m in means]
            stds = [0.0 if not math.isfinite(s) else s for s in stds]
            ax.bar(x + (k - (len(approaches) - 1) / 2) * width, means, width, yerr=stds,
                   capsize=3, label=approach)
        ax.set_xticks(x, [density_label(d) for d in densities])
        ax.set_xlabel("occupancy density (bricks/m²)")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.legend()

    for key, title, ylabel in FIGURES:
        fig, ax = plt.subplots(figsize=(5, 3.6))
        draw(ax, key, title, ylabel)
        files[f"fig_{key}"] = stats.save_figure(fig, out_dir / f"fig_{key}.png", 100)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for ax, (key, title, ylabel) in zip(axes.ravel(), FIGURES[:4], strict=True):
        draw(ax, key, title, ylabel)
    fig.suptitle(f"{' vs '.join(approaches)} sorting (cf. thesis Fig. 2.16)")
    files["figures"] = stats.save_figure(fig, out_dir / "figures.png", 100)
    return files


def analyse(rows: Sequence[Mapping[str, Any]], config: Mapping[str, Any],
            ) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]], str]:
    """Rows of a sweep -> (runs with derived ratios, summary per density and approach,
    paired t-tests, Markdown report). Needs nothing but the rows and the sweep's config."""
    runs = [derive(dict(r)) for r in rows]
    trees: dict[str, str] = dict(config["trees"])
    densities = [float(d) for d in config["densities"]]
    approaches = list(trees)
    ok = [r for r in runs if r.get("status") != ERROR]
    metrics = list(METRICS) + list(DERIVED)
    summary = []
    for d in densities:
        for a in approaches:
            group = [r for r in ok if r["density"] == d and r["approach"] == a]
            g = stats.group_summary(group, ["density", "approach"], metrics)
            entry = g[0] if g else {"density": d, "approach": a, "n": 0, **{
                f"{m}_{s}": math.nan for m in metrics for s in ("mean", "std")}}
            entry["n_ok"] = entry.pop("n")
            entry["n_errors"] = sum(1 for r in runs if r["density"] == d and r["approach"] == a
                                    and r.get("status") == ERROR)
            summary.append(entry)
    ttests: list[dict[str, Any]] = []
    for a, b in combinations(approaches, 2):
        for t in stats.paired_tests(ok, group="density", approach="approach", pair="trial",
                                    a=a, b=b, metrics=TESTED):
            ttests.append({"pair": f"{a} vs {b}", **t})
    n_bricks = int(config["bricks"])
    scenes = ("the pathological scene of Fig. 2.19" if config.get("pathological")
              else "density")
    header = (f"# Sorting in clutter: {' vs '.join(approaches)}\n\n"
              f"{n_bricks} bricks, {config['trials']} trials per {scenes}, base seed "
              f"{config['seed']}, sort by {config['sort_by']}, depth noise "
              f"{config.get('depth_noise', 'none')}; trees: "
              + ", ".join(f"{a} = `{t}`" for a, t in trees.items()) + ".")
    return runs, summary, ttests, _markdown(summary, ttests, approaches, header, n_bricks)


def write_report(results: Results, out_dir: Path, figures: bool = True) -> Result:
    """Tables (``runs.csv``, ``summary.csv``, ``ttests.csv``, ``summary.md``) and figures
    from a sweep's results alone."""
    runs, summary, ttests, md = analyse(results.rows, results.config)
    if results.missing:
        md += (f"\n{len(results.missing)} of {len(results.header.jobs)} runs have not run yet "
               "(the sweep was stopped; `--resume` finishes it).\n")
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {
        "results": results.path,
        "runs": stats.write_csv(out_dir / "runs.csv", runs),
        "summary": stats.write_csv(out_dir / "summary.csv", summary),
        "ttests": stats.write_csv(out_dir / "ttests.csv", ttests,
                                  fieldnames=None if ttests else ["density", "metric"]),
    }
    (out_dir / "summary.md").write_text(md, encoding="utf-8")
    files["summary_md"] = out_dir / "summary.md"
    if figures:
        approaches = list(results.config["trees"])
        densities = [float(d) for d in results.config["densities"]]
        files.update(_figures(summary, approaches, densities, out_dir))
    return Result(runs, summary, ttests, md, files)


def report(results: Results, out_dir: Path) -> str:
    """The experiment's report (``bt-clutter experiment report DIR``): Markdown."""
    return write_report(results, out_dir).markdown


EXPERIMENT = Experiment("sorting", episode=episode, report=report, label="runs")


def sweep_config(trees: Mapping[str, str], densities: Sequence[float], n_bricks: int,
                 trials: int, seed: int, sort_by: str, max_ticks: int | None,
                 depth_noise: str = noise.DEFAULT) -> dict[str, Any]:
    """The options that define the jobs (stored in the results header)."""
    return {"trees": dict(trees), "densities": [float(d) for d in densities],
            "bricks": n_bricks, "trials": trials, "seed": seed, "sort_by": sort_by,
            "max_ticks": max_ticks, "pathological": list(densities) == [PATHOLOGICAL],
            "depth_noise": depth_noise}


def run_experiment(trees: Mapping[str, str] | None = None,
                   densities: Sequence[float] = DENSITIES, n_bricks: int = 18,
                   trials: int = DEFAULT_TRIALS,
                   seed: int = 0, workers: int = 1, out_dir: str | Path = "out/sorting",
                   sort_by: str = "color", run: RunFn | None = None,
                   max_ticks: int | None = None, progress: bool = True,
                   figures: bool = True, backend: Backend | None = None,
                   resume: bool = False, pins: Mapping[str, Any] | None = None,
                   depth_noise: str = noise.DEFAULT) -> Result:
    """Run every approach in ``trees`` on ``trials`` scenes per density; write the
    results, tables and figures to ``out_dir`` and return them. ``run`` is called as
    ``run(tree_path, scene=bricks, seed=s, params={"sort_by": ...}, max_ticks=...)``
    and must return a run summary (``status``, ``ticks``, ``metrics``); it must be
    a module-level function (it is pickled into the worker processes). ``None``
    means :func:`default_run` (``bt_clutter.runner.run_tree``). ``backend``
    defaults to ``workers`` local processes. ``pins`` fixes random streams of every
    run (:func:`bt_clutter.seeds.parse_pins`, ``--pin``). ``depth_noise``: the camera's
    (world parameter ``depth_noise``; ``"none"`` for perfect depth)."""
    trees = dict(DEFAULT_TREES if trees is None else trees)
    if not trees:
        raise ValueError("no trees to compare")
    if trials < 1:
        raise ValueError("trials must be at least 1")
    densities = [float(d) for d in densities]
    out = Path(out_dir)
    config = sweep_config(trees, densities, n_bricks, trials, seed, sort_by, max_ticks,
                          depth_noise)
    fixed = parse_pins(pins)
    if fixed:
        config["pins"] = fixed
    engine.check_output_dir(out)  # before the scene files are written
    if resume:
        engine.check_resumable(out, EXPERIMENT.name, config)
    jobs = engine.pinned(make_jobs(trees, densities, n_bricks, trials, seed, sort_by,
                                   max_ticks, out, depth_noise), fixed)
    experiment = EXPERIMENT if run is None else replace(EXPERIMENT,
                                                        episode=partial(episode, run=run))
    results = run_sweep(experiment, jobs, out, config=config,
                        backend=backend or LocalBackend(workers), resume=resume,
                        progress=progress)
    return write_report(results, out, figures=figures)


# --------------------------------------------------------------------------- CLI


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``bt-clutter experiment sorting``."""
    parser.add_argument("--densities", type=float, nargs="+", default=list(DENSITIES),
                        metavar="D", help="occupancy densities in bricks/m² "
                                          "(default: the thesis' 276.5 526.3 857.1)")
    parser.add_argument("--trials", type=int, default=DEFAULT_TRIALS,
                        help=f"scenes per density (default {DEFAULT_TRIALS})")
    parser.add_argument("--pathological", action="store_true",
                        help="the packed, level-topped scene of Fig. 2.19 (Table 2.2) "
                             "instead of the densities")
    parser.add_argument("--bricks", type=int, default=18, help="bricks per scene (default 18)")
    parser.add_argument("--seed", type=int, default=0, help="base seed of the scenes (default 0)")
    parser.add_argument("--out", default="out/sorting", help="output directory")
    parser.add_argument("--sort-by", choices=("color", "size"), default="color",
                        help="sort into bins by colour or size (default color)")
    parser.add_argument("--naive", default=DEFAULT_TREES["naive"], metavar="TREE",
                        help=f"tree of the naive approach (default {DEFAULT_TREES['naive']})")
    parser.add_argument("--thesis", default=DEFAULT_TREES["thesis"], metavar="TREE",
                        help="tree of the thesis' manipulation-aided approach "
                             f"(default {DEFAULT_TREES['thesis']})")
    parser.add_argument("--efficient", default=DEFAULT_TREES["efficient"], metavar="TREE",
                        help=f"tree of the efficient sorter (default {DEFAULT_TREES['efficient']})")
    parser.add_argument("--approaches", nargs="+", choices=tuple(DEFAULT_TREES),
                        default=list(DEFAULT_TREES), metavar="NAME",
                        help="which approaches to run (default: all three)")
    parser.add_argument("--max-ticks", type=int, default=None,
                        help="tick limit per run (default: the runner's)")
    noise.add_argument(parser)
    engine.add_arguments(parser)


def main(args: argparse.Namespace) -> int:
    """Run the experiment from parsed options; print the Markdown summary."""
    if args.trials < 1 or args.bricks < 2 or args.workers < 1:
        print("error: --trials and --workers must be at least 1, --bricks at least 2",
              file=sys.stderr)
        return 2
    try:
        chosen = {"naive": args.naive, "thesis": args.thesis, "efficient": args.efficient}
        result = run_experiment(trees={a: chosen[a] for a in args.approaches},
                                densities=[PATHOLOGICAL] if args.pathological else args.densities,
                                n_bricks=args.bricks,
                                trials=args.trials, seed=args.seed, out_dir=args.out,
                                sort_by=args.sort_by, max_ticks=args.max_ticks,
                                backend=engine.backend_from(args), resume=args.resume,
                                progress=not args.no_progress, pins=parse_pins(args.pin),
                                depth_noise=args.depth_noise)
    except ValueError as exc:  # bad options, an unresumable results file, a missing backend
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(result.markdown)
    print(f"wrote {', '.join(str(p) for p in result.files.values())}", file=sys.stderr)
    errors = sum(1 for r in result.runs if r.get("status") == ERROR)
    if errors:
        print(f"{errors} of {len(result.runs)} runs raised errors (see runs.csv)",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    engine.run_script(argparse.ArgumentParser(prog="bt-clutter experiment sorting"),
                      add_arguments, main)
