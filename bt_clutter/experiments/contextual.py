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
  ``contextual-sc-per-action`` (one object per categorize action). ``pomcp``, the
  POMDP peer (:mod:`bt_clutter.planners.pomcp`), runs ``--pomcp-simulations``
  per decision; ``--planners ... pomcp-10x`` adds it at ten times as many;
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
from the rows alone (:func:`report`, with the tables and figures of
:mod:`bt_clutter.experiments.contextual_report`; ``bt-clutter experiment report DIR``
redraws it). Output: ``results.jsonl``, ``searches.csv``, ``contextual.md`` and
``fig4_6.png``, ``fig4_7.png``, ``prior.png``, ``scaling.png``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from bt_clutter.experiments import engine, noise
from bt_clutter.experiments.backends import Backend
from bt_clutter.experiments.engine import Experiment, Job, run_sweep
from bt_clutter.experiments.results import Results

PLANNERS = ("random", "move-only", "contextual-sc", "contextual-sc-per-action", "contextual-mc",
            "pomcp", "pomcp-10x")
# The thesis study's planners by default (pomcp-10x, ten times pomcp's simulations, on demand).
DEFAULT_PLANNERS = PLANNERS[:-1]
LABELS = {"random": "Random", "move-only": "Move-only", "contextual-sc": "Contextual-SC",
          "contextual-sc-per-action": "Contextual-SC per action", "contextual-mc": "Contextual-MC",
          "pomcp": "POMCP", "pomcp-10x": "POMCP 10x"}
# A planner's seed stream is its place in this list: planners added later go at the end, so
# the planners before keep their seeds (and their searches) from one version to the next.
SEED_ORDER = ("random", "move-only", "contextual-sc", "contextual-mc", "contextual-sc-per-action",
              "pomcp", "pomcp-10x")
# POMCP's simulations per decision in the experiment: calibrated so that its mean decision
# time matches contextual-MC's on the 4x5 worlds (docs/results/contextual-pomcp.md); the
# pomcp-10x row runs --pomcp-10x-simulations (default ten times as many).
POMCP_SIMULATIONS = 50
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
    pomcp_simulations: int = POMCP_SIMULATIONS  # pomcp's budget
    pomcp_10x_simulations: int = 0  # pomcp-10x's (0: ten times pomcp's)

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
        params: dict[str, Any] = {
            "planner": self.planner, "context": self.planner_context,
            "threshold": self.threshold, "max_horizon": self.max_horizon,
            "target_outcome": self.target_outcome, "max_steps": self.max_steps,
            "max_categorized": self.max_categorized}
        labels: dict[str, Any] = {}
        if self.planner.startswith("pomcp"):
            sims = self.pomcp_simulations
            if self.planner == "pomcp-10x":
                sims = self.pomcp_10x_simulations or 10 * sims
            params.update(planner="pomcp", pomcp_simulations=sims)
            labels["pomcp_simulations"] = sims
            if self.pomcp_simulations != POMCP_SIMULATIONS or self.pomcp_10x_simulations:
                suffix += f"-sims{sims}"
        return Job(
            f"{self.study}-{self.rows}x{self.cols}-k{self.index}-{self.planner}{suffix}",
            seed=self.planner_seed, tree="contextual_search",
            scene={"context": self.world_context, "rows": self.rows, "cols": self.cols,
                   "objects": objects, "depth": self.depth, "seed": self.world_seed,
                   "categorizer": self.categorizer},
            params=params,
            world_params={"context": self.world_context},
            labels={"study": self.study, "index": self.index, "planner": self.planner,
                    "rows": self.rows, "cols": self.cols, "objects": self.objects,
                    "depth": self.depth, "planner_context": self.planner_context,
                    "world_context": self.world_context,
                    "categorizer": self.categorizer, "max_categorized": self.max_categorized,
                    "world_seed": self.world_seed, **labels})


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
                    primitives=slots, record=record, pins=dict(job.pins))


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
                    planners: Sequence[str] = DEFAULT_PLANNERS,
                    pomcp_simulations: int = POMCP_SIMULATIONS,
                    pomcp_10x_searches: int | None = None,
                    pomcp_10x_simulations: int = 0) -> list[Search]:
    """Fig. 4.6/4.7's searches: ``n`` per planner over 14-16 objects and depth 1-3
    (pomcp-10x: the first ``pomcp_10x_searches`` worlds only, when given)."""
    limit = n if pomcp_10x_searches is None else min(n, pomcp_10x_searches)
    return [Search(k, p, objects=14 + k % 3, depth=1 + (k // 3) % 3, seed=seed,
                   categorizer=categorizer, world_context=context, planner_context=context,
                   pomcp_simulations=pomcp_simulations,
                   pomcp_10x_simulations=pomcp_10x_simulations)
            for k in range(n) for p in planners if p != "pomcp-10x" or k < limit]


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


def report(results: Results, out_dir: Path) -> str:
    """``searches.csv``, ``contextual.md`` and the figures, from the results file alone
    (:mod:`bt_clutter.experiments.contextual_report`)."""
    from bt_clutter.experiments.contextual_report import report_from_rows
    from bt_clutter.experiments.stats import write_report

    return write_report(results, out_dir, rows_csv="searches.csv", markdown="contextual.md",
                        label="searches", tables=report_from_rows)


EXPERIMENT = Experiment("contextual", episode=episode, report=report, label="searches",
                        wall_clock=("wall_time_s", "planning_ms", "max_decision_ms",
                                    "decision_ms"))


def study_searches(study: str, args: argparse.Namespace) -> list[Search]:
    if study == "thesis":
        return thesis_searches(args.searches, args.seed, args.categorizer, args.context,
                               args.planners or DEFAULT_PLANNERS, args.pomcp_simulations,
                               args.pomcp_10x_searches, args.pomcp_10x_simulations)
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
    parser.add_argument("--depths", type=int, nargs="+", default=[1],
                        help="shelf: target depths, rows in front of the target (default 1)")
    parser.add_argument("--max-moves", type=int, default=None,
                        help="shelf: the move budget 'found' counts within (default 5 per "
                        "depth row: 10 on 2 rows, 15 on 3)")
    parser.add_argument("--shelf-depth-noise", choices=noise.CHOICES, default=noise.DEFAULT,
                        help="shelf: the camera's depth noise, kinect (default) or none "
                             "(the grid world has no camera)")
    parser.add_argument("--shelf-categorizer", default="shelf", choices=("shelf", "oracle"),
                        help="shelf: the categorize slot, shelf_contextual.categorize (perception, "
                        "default) or categorize.oracle")
    parser.add_argument("--study", default="all", choices=(*STUDIES, "all"),
                        help="which study to run (default: all; prior includes thesis)")
    parser.add_argument("--context", default="default",
                        help="thesis study: the context worlds are sampled from and planners "
                        "believe (default; thesis-levels: 4 / 1 / 0.25)")
    parser.add_argument("--planners", nargs="+", default=None, choices=PLANNERS,
                        help="thesis study (and shelf): only these planners (default: all but "
                        "pomcp-10x; the shelf runs the thesis' planners only)")
    parser.add_argument("--pomcp-simulations", type=int, default=POMCP_SIMULATIONS,
                        help=f"POMCP simulations per decision (default {POMCP_SIMULATIONS}, "
                        "calibrated to contextual-MC's decision time; pomcp-10x: ten times)")
    parser.add_argument("--pomcp-10x-simulations", type=int, default=0,
                        help="pomcp-10x's simulations per decision (default: ten times "
                        "--pomcp-simulations; set it to reach ten times contextual-MC's "
                        "decision time, as POMCP's particle sampling costs a fixed time)")
    parser.add_argument("--pomcp-10x-searches", type=int, default=None,
                        help="pomcp-10x on the first N worlds only (default: all; it takes "
                        "about ten times pomcp's time)")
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
    config = {"studies": studies, "searches": args.searches,
              "prior_searches": args.prior_searches, "scaling_searches": args.scaling_searches,
              "categorizer": args.categorizer, "seed": args.seed, "context": args.context,
              "pomcp_simulations": args.pomcp_simulations,
              "pomcp_10x_searches": args.pomcp_10x_searches,
              "pomcp_10x_simulations": args.pomcp_10x_simulations}
    return engine.main_from(args, EXPERIMENT, [s.job for s in searches], args.out, config,
                            "contextual.md, searches.csv and figures")


if __name__ == "__main__":  # pragma: no cover
    engine.run_script(argparse.ArgumentParser(description="Thesis chapter 4 experiments"),
                      add_arguments, main)
