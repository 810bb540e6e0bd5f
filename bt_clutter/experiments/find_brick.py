"""Finding one described brick in a pile: ``bt-clutter experiment find-brick``.

Each generated scene (:func:`bt_clutter.sim.find_scenes.find_scene`: a dense, partly
piled tabletop scene holding exactly one brick of the description, buried under
another brick in two of every three scenes) is run by both trees, so the comparison
is paired by scene:

* ``find``: ``trees/find_brick.yaml`` -- pick the brick as soon as it is seen pickable,
  else perturb the region most likely to hide it;
* ``sort``: ``trees/find_brick_sort.yaml`` -- the baseline: sort everything until the
  brick is binned.

Reported per tree (from the results file alone): found and binned (ground truth: the
brick in its bin), found and binned within :data:`WITHIN` manipulations, manipulations
(picks, spreads and tumbles, attempts included), other bricks moved (> 1 cm, binned or
lost) and binned, what the robot sensed (``binned_sensed``), per buried / free scene
and overall; the buried fraction of the scenes; a paired t-test
(:func:`scipy.stats.ttest_rel`) of manipulations and other bricks moved between the
trees. Output: ``results.jsonl``, ``episodes.csv``, ``find_brick.md``,
``manipulations.png``; one scene file per scene under ``scenes/``::

    bt-clutter experiment find-brick --scenes 30 --workers 1 --out out/find-brick
    bt-clutter experiment report out/find-brick       # redraw without rerunning
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments import engine, noise, stats
from bt_clutter.experiments.engine import ERROR, Experiment, Job
from bt_clutter.experiments.results import Results

TREES: dict[str, str] = {"find": "find_brick", "sort": "find_brick_sort"}
WITHIN = 6  # the budget: found and binned within 6 manipulations
DEFAULT_SCENES = 30
# Scene generator settings (sim.find_scenes): 12 bricks at the thesis' densest clutter.
BRICKS, DENSITY, PILED = 12, 857.1, 4
# Keys of the run summary's metrics copied into each row.
METRICS = ("found_and_binned", "binned_sensed", "manipulations", "pickup_attempts",
           "spreads", "tumbles", "other_bricks_moved", "other_bricks_binned",
           "described_bricks", "lost_objects", "sim_time_s", "wall_time_s")


def scene_seed(base: int, trial: int) -> int:
    """Seed of one scene, derived from the base seed and the scene's index only."""
    return int(np.random.SeedSequence([base, 22, trial]).generate_state(1)[0])


def is_buried(trial: int) -> bool:
    """Two of every three scenes bury the brick (scenes 0, 1, 3, 4, ...)."""
    return trial % 3 != 2


def make_jobs(scenes: int, seed: int, color: str, size: str, out_dir: Path,
              depth_noise: str = noise.DEFAULT, trees: Mapping[str, str] = TREES,
              n_bricks: int = BRICKS, density: float = DENSITY, piled: int = PILED,
              max_ticks: int | None = None) -> list[Job]:
    """One job per (scene, tree); the scenes are written to ``out_dir/scenes/``."""
    from bt_clutter.sim.find_scenes import covering, find_scene
    from bt_clutter.sim.scene_file import Scene, scene_to_yaml

    jobs: list[Job] = []
    scene_dir = out_dir / "scenes"
    scene_dir.mkdir(parents=True, exist_ok=True)
    for trial in range(scenes):
        s = scene_seed(seed, trial)
        buried = is_buried(trial)
        bricks, k = find_scene(n_bricks=n_bricks, density=density, piled=piled, color=color,
                               size=size, buried=buried, seed=s)
        name = f"s{trial}"
        path = scene_dir / f"{name}.yaml"
        path.write_text(f"# find_scene(n_bricks={n_bricks}, density={density}, piled={piled}, "
                        f"color={color!r}, size={size!r}, buried={buried}, seed={s}): "
                        f"the {color} {size} is brick {k}\n"
                        + scene_to_yaml(Scene(bricks, sort_by="color", name=name)),
                        encoding="utf-8")
        labels = {"trial": trial, "seed": s, "scene": str(path.relative_to(out_dir)),
                  "buried": int(covering(bricks, k) > 0), "covering": covering(bricks, k)}
        for approach, tree in trees.items():
            jobs.append(Job(f"{name}-{approach}", seed=s, tree=tree, scene=tuple(bricks),
                            params={"color": color, "size": size, "sort_by": "color"},
                            world_params={"depth_noise": depth_noise}, max_ticks=max_ticks,
                            labels={**labels, "approach": approach, "tree": tree}))
    return jobs


def default_run(tree: str, **kwargs: Any) -> dict[str, Any]:
    """``bt_clutter.runner.run_tree``, imported when first used."""
    from bt_clutter.runner import run_tree

    return run_tree(tree, **kwargs)


def episode(job: Job) -> dict[str, Any]:
    """Run one tree on one scene; the summary's metrics flattened into a row."""
    if job.tree is None:
        raise ValueError(f"find-brick job {job.id} names no tree")
    summary = default_run(job.tree, scene=list(job.scene), seed=job.seed,
                          params=dict(job.params), max_ticks=job.max_ticks,
                          pins=dict(job.pins), world_params=dict(job.world_params))
    metrics = summary.get("metrics") or {}
    row: dict[str, Any] = {"status": summary.get("status"), "reason": summary.get("reason", ""),
                           "ticks": summary.get("ticks")}
    for key in METRICS:
        row[key] = metrics.get(key)
    return row


# --------------------------------------------------------------------------- report


def within(row: Mapping[str, Any], budget: int = WITHIN) -> int:
    """1 when the brick was found and binned within ``budget`` manipulations."""
    return int(bool(row.get("found_and_binned")) and float(row.get("manipulations") or 0)
               <= budget)


def _pct(values: Sequence[float]) -> str:
    return f"{100.0 * float(np.mean(values)):.1f} %" if values else "n/a"


def _mean_std(rows: Sequence[Mapping[str, Any]], key: str, digits: int = 2) -> str:
    values = [float(r[key]) for r in rows if r.get(key) is not None]
    if not values:
        return "n/a"
    return stats.fmt_mean_std(float(np.mean(values)), float(np.std(values, ddof=1))
                              if len(values) > 1 else 0.0, digits)


def summary_rows(rows: Sequence[Mapping[str, Any]]) -> list[list[str]]:
    """The results table: per tree, all scenes then buried and free scenes."""
    body = []
    for approach in TREES:
        for part, keep in (("all", None), ("buried", 1), ("free", 0)):
            group = [r for r in rows if r.get("approach") == approach
                     and (keep is None or int(r.get("buried", 0)) == keep)]
            if not group:
                continue
            found = [float(bool(r.get("found_and_binned"))) for r in group]
            body.append([approach, part, str(len(group)), _pct(found),
                         _pct([float(within(r)) for r in group]),
                         _mean_std(group, "manipulations"),
                         _mean_std(group, "other_bricks_moved"),
                         _mean_std(group, "other_bricks_binned"),
                         _pct([float(bool(r.get("binned_sensed"))) for r in group]),
                         _mean_std(group, "sim_time_s", 0)])
    return body


def paired(rows: Sequence[Mapping[str, Any]], metric: str) -> stats.TTest:
    """Paired t-test of ``metric``, find vs sort, paired by scene."""
    side = {a: {r["trial"]: r for r in rows if r.get("approach") == a} for a in TREES}
    keys = sorted(k for k in side["find"] if k in side["sort"])
    return stats.paired_ttest([side["find"][k].get(metric) for k in keys],
                              [side["sort"][k].get(metric) for k in keys])


def plot(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Manipulations of the baseline against the find tree's, one point per scene."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    side = {a: {r["trial"]: r for r in rows if r.get("approach") == a} for a in TREES}
    keys = sorted(k for k in side["find"] if k in side["sort"])
    fig, ax = plt.subplots(figsize=(4.6, 4.2))
    for buried, marker in ((1, "o"), (0, "s")):
        ks = [k for k in keys if int(side["find"][k].get("buried", 0)) == buried]
        ax.scatter([side["find"][k]["manipulations"] for k in ks],
                   [side["sort"][k]["manipulations"] for k in ks], marker=marker,
                   alpha=0.7, label="buried" if buried else "free")
    top = max([1.0] + [float(side[a][k]["manipulations"] or 0) for a in TREES for k in keys])
    ax.plot([0, top], [0, top], "k:", lw=1)
    ax.set_xlabel("find_brick: manipulations")
    ax.set_ylabel("find_brick_sort (baseline): manipulations")
    ax.set_title("Manipulations per scene")
    ax.legend()
    return stats.save_figure(fig, path, 100)


def tables(rows: Sequence[dict[str, Any]], out_dir: Path, config: Mapping[str, Any]) -> str:
    ok = [r for r in rows if r.get("status") != ERROR]
    scenes = {r["trial"]: int(r.get("buried", 0)) for r in ok}
    heads = ["Tree", "Scenes", "Runs", "Found and binned",
             f"Found and binned within {WITHIN} manipulations", "Manipulations",
             "Other bricks moved", "Other bricks binned", "Binned (robot's senses)",
             "Sim time (s)"]
    parts = [f"# Finding a {config['color']} {config['size']}: find_brick vs sorting "
             "everything", "",
             f"{len(scenes)} generated scenes ({config['bricks']} bricks at "
             f"{config['density']:g} bricks/m², {config['piled']} asked piled; base seed "
             f"{config['seed']}; depth noise {config['depth_noise']}); the "
             f"{config['color']} {config['size']} is buried under another brick in "
             f"{sum(scenes.values())} of {len(scenes)} scenes "
             f"(buried fraction {sum(scenes.values()) / max(1, len(scenes)):.2f}). Trees: "
             + ", ".join(f"{a} = `{t}`" for a, t in TREES.items()) + ".", "",
             "## Results (mean ± std over scenes)", "",
             stats.markdown_table(heads, summary_rows(ok), ["l", "l"] + ["r"] * 8), "",
             "## Paired t-tests (find vs sort, paired by scene)", ""]
    tbody = []
    for metric in ("manipulations", "other_bricks_moved"):
        t = paired(ok, metric)
        tbody.append([metric, stats.fmt_number(t.mean_a), stats.fmt_number(t.mean_b), t.n,
                      stats.fmt_number(t.statistic, 3), stats.fmt_p(t.pvalue)])
    parts += [stats.markdown_table(["Metric", "mean find", "mean sort", "pairs", "t", "p"],
                                   tbody, ["l", "r", "r", "r", "r", "r"]), "",
              "Found and binned is ground truth (the brick in its bin); binned (robot's "
              "senses) is the tree's own verdict: a pick that held a brick perceived with "
              "the description. Manipulations count picks, spreads and tumbles, failed "
              "attempts included; other bricks moved counts the other bricks displaced by "
              "more than 1 cm, binned or lost. n/a: undefined (fewer than 2 pairs, or no "
              "variance)."]
    if any(r.get("manipulations") is not None for r in ok):
        plot(ok, out_dir / "manipulations.png")
        parts += ["", "![manipulations per scene](manipulations.png)"]
    return "\n".join(parts) + "\n"


def report(results: Results, out_dir: Path) -> str:
    """The experiment's report (``bt-clutter experiment report DIR``): Markdown."""
    config = results.config
    return stats.write_report(results, out_dir, rows_csv="episodes.csv",
                              markdown="find_brick.md", label="runs",
                              tables=lambda rows, out: tables(rows, out, config))


EXPERIMENT = Experiment("find-brick", episode=episode, report=report, label="runs")


# --------------------------------------------------------------------------- CLI


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``bt-clutter experiment find-brick``."""
    from bt_clutter.domain.duplo import BRICK_SIZES, COLORS

    parser.add_argument("--scenes", type=int, default=DEFAULT_SCENES,
                        help=f"generated scenes, each run by both trees (default "
                             f"{DEFAULT_SCENES}; two of every three bury the brick)")
    parser.add_argument("--color", choices=tuple(COLORS), default="red",
                        help="colour of the brick to find (default red)")
    parser.add_argument("--size", choices=tuple(BRICK_SIZES), default="2x4",
                        help="its size class (default 2x4)")
    parser.add_argument("--seed", type=int, default=0, help="base seed of the scenes")
    parser.add_argument("--max-ticks", type=int, default=None,
                        help="tick limit per run (default: the runner's)")
    parser.add_argument("--out", default="out/find-brick", help="output directory")
    noise.add_argument(parser)
    engine.add_arguments(parser)


def main(args: argparse.Namespace) -> int:
    if args.scenes < 1:
        print("error: --scenes must be at least 1", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        engine.check_output_dir(out)
        jobs = make_jobs(args.scenes, args.seed, args.color, args.size, out, args.depth_noise,
                         max_ticks=args.max_ticks)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    config = {"scenes": args.scenes, "seed": args.seed, "color": args.color,
              "size": args.size, "bricks": BRICKS, "density": DENSITY, "piled": PILED,
              "trees": dict(TREES), "depth_noise": args.depth_noise,
              "max_ticks": args.max_ticks}
    return engine.main_from(args, EXPERIMENT, jobs, out, config,
                            "episodes.csv, find_brick.md, manipulations.png")


if __name__ == "__main__":  # pragma: no cover
    engine.run_script(argparse.ArgumentParser(prog="bt-clutter experiment find-brick"),
                      add_arguments, main)
