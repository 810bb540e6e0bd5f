"""``bt-clutter experiment perception``: how well the tabletop pipeline sees, in the task world.

Each scene is built by the sorting task's own world
(:class:`~bt_clutter.sim.tabletop.TabletopWorld`: the same bricks, masses,
friction, table and camera the robot works with), rendered by the head
camera, perceived from the frame alone, and only *then* compared with the
simulator's truth through the world's oracle methods:

* true neighbours: pairs of bricks whose collision shapes come closer than
  ``neighbour_gap``; true regions: bricks connected by distances below
  ``region_gap``; a true region is piled when some brick's lowest point is
  clearly above the table, cluttered when some pair in it are neighbours,
  else uncluttered;
* a true region is matched to the perceived region holding most of its
  pixels (segmentation mask; the points map back to their pixels exactly);
  a perceived brick to the body owning most of its pixels.

Size accuracy is scored over the bricks whose size perception claims (``size_known``,
:func:`bt_clutter.perception.bricks.size_known`): the denominator is the matched
perceived bricks with ``size_known`` true; a size-unknown brick counts neither right
nor wrong there, and the share of matched bricks with a claim is reported beside it.
Two more figures keep that honest: the accuracy over every matched brick (its
``size``, a best guess where perception says it does not know), and, over the matched
bricks whose true top face the camera sees whole (at least :data:`WHOLE_TOP` of it
shows in the segmentation mask), the share with a claimed and right size (there an
"unknown" counts as a miss).

The camera is the task world's with depth noise (``--depth-noise``, default ``kinect``:
:mod:`bt_clutter.sim.depth_noise`), drawn from the scene's seed; ``--depth-noise none``
scores perfect depth.

Each scene is one job of the experiment engine (``results.jsonl``,
``--workers``, ``--backend ray``, ``--resume``); the report writes
``perception.json`` and ``perception.md`` from those rows alone::

    bt-clutter experiment perception --out out/perception
    bt-clutter experiment report out/perception

The ground truth here is for measuring only; no belief ever contains it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.beliefs.table import RegionState, TableBelief
from bt_clutter.domain.duplo import BRICK_SIZES, BrickSpec
from bt_clutter.domain.tabletop import TABLE_TOP_Z
from bt_clutter.experiments import engine, noise
from bt_clutter.experiments.engine import ERROR, Experiment, Job
from bt_clutter.experiments.results import Results
from bt_clutter.perception.cloud import points_to_pixels
from bt_clutter.perception.tabletop import perceive, run_pipeline, tabletop_params
from bt_clutter.seeds import SENSOR, Streams
from bt_clutter.sim.scenes import generate_scene
from bt_clutter.sim.tabletop import TabletopWorld

# A brick whose lowest point is this far above the table lies on something, metres.
ELEVATED = 0.005
# A brick's top face is seen whole when this share of it shows in the segmentation mask.
WHOLE_TOP = 0.9


@dataclass(frozen=True)
class Truth:
    """Ground-truth regions and states of a settled scene."""

    regions: list[list[int]]  # body ids per true region
    states: list[RegionState]
    neighbours: dict[int, int]  # body -> number of true neighbours


def _components(n: int, pairs: list[tuple[int, int]]) -> np.ndarray:
    if not pairs:
        return np.arange(n)
    a = np.asarray(pairs)
    g = coo_matrix((np.ones(len(a)), (a[:, 0], a[:, 1])), (n, n))
    return connected_components(g, directed=False)[1]


def ground_truth(world: TabletopWorld, region_gap: float, neighbour_gap: float) -> Truth:
    """True regions and states from the simulator (collision geometry and poses)."""
    bodies = world.truth_body_ids()
    n = len(bodies)
    near_pairs, touch_pairs = [], []
    for i, j, d in world.truth_gaps(region_gap):
        if d < region_gap:
            near_pairs.append((i, j))
        if d < neighbour_gap:
            touch_pairs.append((i, j))
    labels = _components(n, near_pairs)
    elevated = [low > ELEVATED for low in world.truth_lowest_points()]
    counts = {b: 0 for b in bodies}
    for i, j in touch_pairs:
        counts[bodies[i]] += 1
        counts[bodies[j]] += 1
    regions, states = [], []
    for r in sorted(set(labels.tolist()), key=lambda r: int(np.flatnonzero(labels == r)[0])):
        members = [i for i in range(n) if labels[i] == r]
        regions.append([bodies[i] for i in members])
        if any(elevated[i] for i in members):
            states.append(RegionState.PILED)
        elif any(counts[bodies[i]] > 0 for i in members):
            states.append(RegionState.CLUTTERED)
        else:
            states.append(RegionState.UNCLUTTERED)
    return Truth(regions=regions, states=states, neighbours=counts)


def top_visible(frame: CameraFrame, seg: np.ndarray, body: int, spec: BrickSpec,
                n: int = 9) -> float:
    """Share of a true brick's top face (``n`` x ``n`` samples, its pose ``spec``) whose
    pixels show that body in the segmentation mask ``seg``: what the camera sees of it."""
    length, width, height = BRICK_SIZES[spec.size]
    g = (np.arange(n) + 0.5) / n - 0.5
    gu, gv = (a.ravel() for a in np.meshgrid(g * length, g * width))
    c, s = math.cos(spec.yaw), math.sin(spec.yaw)
    pts = np.c_[spec.x + c * gu - s * gv, spec.y + s * gu + c * gv,
                np.full(n * n, TABLE_TOP_Z + spec.z + height / 2)]
    return float(np.mean(_owner(frame, seg, pts) == body))


def _owner(frame: CameraFrame, seg: np.ndarray, points: np.ndarray) -> np.ndarray:
    u, v = points_to_pixels(frame, points)
    return seg[v, u]


def _majority_bodies(frame: CameraFrame, seg: np.ndarray, belief: TableBelief,
                     bodies: Sequence[int]) -> dict[int, int]:
    """Brick id -> the body owning most of its points (perceived bricks matched to truth)."""
    out = {}
    for brick in belief.bricks:
        owners = _owner(frame, seg, brick.points)
        owners = owners[np.isin(owners, bodies)]
        if len(owners):
            out[brick.id] = int(np.bincount(owners).argmax())
    return out


def score_tracking(world: TabletopWorld, before: TableBelief, frame: CameraFrame,
                   seg: np.ndarray, params: Mapping[str, Any] | None = None,
                   seed: int = 0, streams: Streams | None = None) -> dict[str, int]:
    """Perturb a perceived scene as a sorting round does -- the two highest bricks taken
    away, two others shifted 1.5 cm -- observe again with the previous belief and count
    the bricks seen both times that kept their id (perception.tracking). ``seed``
    moves the bricks; the observation draws from ``streams`` (default ``Streams(0)``)."""
    rng = np.random.default_rng(seed)
    bodies = world.truth_body_ids()
    specs = world.truth_bricks()
    first = _majority_bodies(frame, seg, before, bodies)
    seen = sorted(set(first.values()))
    order = sorted(seen, key=lambda b: -specs[bodies.index(b)].z)
    taken, rest = order[:2], order[2:]
    for k, body in enumerate(taken):  # picked: into a bin's corner, out of the table's view
        i = bodies.index(body)
        world.teleport_brick(i, (-0.3 - 0.05 * k, 0.6, -0.6))
    for body in rng.permutation(rest)[:2].tolist():
        i = bodies.index(int(body))
        sp = specs[i]
        d = rng.normal(size=2)
        d = 0.015 * d / np.linalg.norm(d)
        world.teleport_brick(i, (sp.x + d[0], sp.y + d[1], sp.z + 0.002), sp.yaw)
    world.step(0.5)
    frame2, seg2 = world.observe_with_truth()
    streams = streams if streams is not None else Streams(0)
    after = perceive(frame2, before, rng=streams.perception(), **tabletop_params(**(params or {})))
    second = _majority_bodies(frame2, seg2, after, bodies)
    id_of_first = {body: bid for bid, body in first.items()}
    both = [(bid, body) for bid, body in second.items() if body in id_of_first]
    kept = sum(1 for bid, body in both if id_of_first[body] == bid)
    return {"tracked_bricks": len(both), "ids_kept": kept}


def score_scene(world: TabletopWorld, params: Mapping[str, Any] | None = None,
                streams: Streams | None = None) -> dict[str, Any]:
    """Perceive one settled scene and compare with its ground truth; the observations
    draw from ``streams``' perception stream (default ``Streams(0)``)."""
    prm = tabletop_params(**(params or {}))
    streams = streams if streams is not None else Streams(0)
    frame, seg = world.observe_with_truth()
    belief: TableBelief = run_pipeline(frame, prm, rng=streams.perception())
    truth = ground_truth(world, prm["region_gap"], prm["neighbour_gap"])
    bodies = world.truth_body_ids()
    specs = world.truth_bricks()
    body_index = {b: i for i, b in enumerate(bodies)}

    # Regions: each true region -> perceived region with most of its pixels.
    region_owner = [_owner(frame, seg, r.points) for r in belief.regions]
    state_hits, state_pairs = 0, []
    for members, true_state in zip(truth.regions, truth.states, strict=True):
        votes = [int(np.isin(o, members).sum()) for o in region_owner]
        if not votes or max(votes) == 0:
            state_pairs.append((true_state.value, "unseen"))
            continue
        got = belief.regions[int(np.argmax(votes))].state
        state_pairs.append((true_state.value, got.value))
        state_hits += int(got == true_state)

    # Bricks: each perceived brick -> body owning most of its points.
    color_hits = size_hits = matched = known = known_hits = whole = whole_hits = 0
    seen_whole: dict[int, bool] = {}
    yaw_errors = []
    seen_bodies: set[int] = set()
    for brick in belief.bricks:
        owners = _owner(frame, seg, brick.points)
        owners = owners[np.isin(owners, bodies)]
        if len(owners) == 0:
            continue
        body = int(np.bincount(owners).argmax())
        spec = specs[body_index[body]]
        matched += 1
        seen_bodies.add(body)
        color_hits += int(brick.color == spec.color)
        size_hits += int(brick.size == spec.size)
        known += int(brick.size_known)
        known_hits += int(brick.size_known and brick.size == spec.size)
        if body not in seen_whole:
            seen_whole[body] = top_visible(frame, seg, body, spec) >= WHOLE_TOP
        if seen_whole[body]:
            whole += 1
            whole_hits += int(brick.size_known and brick.size == spec.size)
        if spec.size == "2x4" and brick.neighbours == 0 and brick.size == "2x4":
            true_yaw = spec.yaw
            d = (brick.yaw - true_yaw) % math.pi
            yaw_errors.append(math.degrees(min(d, math.pi - d)))
    visible = {int(b) for b in np.unique(seg) if int(b) in body_index}
    tracking = score_tracking(world, belief, frame, seg, params, streams=streams)
    return {
        **tracking,
        "true_bricks": len(bodies),
        "visible_bricks": len(visible),
        "perceived_bricks": len(belief.bricks),
        "true_regions": len(truth.regions),
        "perceived_regions": len(belief.regions),
        "region_states": state_pairs,
        "state_hits": state_hits,
        "matched_bricks": matched,
        "distinct_matched": len(seen_bodies),
        "color_hits": color_hits,
        "size_hits": size_hits,
        "size_known_bricks": known,
        "size_known_hits": known_hits,
        "whole_top_bricks": whole,
        "whole_top_claimed_hits": whole_hits,
        "yaw_errors_deg": yaw_errors,
    }


def default_scenes(seed: int = 0) -> list[list[BrickSpec]]:
    """The evaluation set, 3 seeds each: a sparse scene (8 bricks, 120 /m², mostly isolated
    bricks) and the thesis' three densities (section 2.6: 276.5, 526.3, 857.1 /m²)."""
    scenes = []
    for rep in range(3):
        for n, density, piled in [(8, 120.0, 0), (12, 276.5, 0), (18, 526.3, 2), (18, 857.1, 4)]:
            for attempt in range(5):  # a packing may fail for a seed: try the next one
                try:
                    scenes.append(
                        generate_scene(
                            n_bricks=n,
                            density=density,
                            piled=piled,
                            seed=seed + 100 * rep + attempt,
                        )
                    )
                    break
                except ValueError:
                    continue
    return scenes


def evaluate(
    scenes: Iterable[Sequence[BrickSpec]] | None = None,
    *,
    params: Mapping[str, Any] | None = None,
    settle_time: float | None = None,
) -> dict[str, Any]:
    """Perception accuracy over ``scenes`` (default :func:`default_scenes`), each built
    by the task world (settling for ``settle_time`` s, default the world's own), in
    this process. ``bt-clutter experiment perception`` runs the same scoring as a
    sweep on the experiment engine."""
    per_scene = []
    settle: dict[str, Any] = {} if settle_time is None else {"settle_time": settle_time}
    for bricks in default_scenes() if scenes is None else scenes:
        with TabletopWorld(bricks, **settle) as world:
            per_scene.append(score_scene(world, params))
    return aggregate(per_scene)


def aggregate(per_scene: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Accuracy figures over scored scenes (rows of :func:`score_scene`)."""
    n_true_regions = sum(s["true_regions"] for s in per_scene)
    matched = sum(s["matched_bricks"] for s in per_scene)
    n_known = sum(s.get("size_known_bricks", 0) for s in per_scene)
    n_whole = sum(s.get("whole_top_bricks", 0) for s in per_scene)
    count_err = [s["perceived_bricks"] - s["true_bricks"] for s in per_scene]
    vis_err = [s["perceived_bricks"] - s["visible_bricks"] for s in per_scene]
    confusion: dict[str, dict[str, int]] = {}
    for s in per_scene:
        for t, g in s["region_states"]:
            confusion.setdefault(t, {}).setdefault(g, 0)
            confusion[t][g] += 1
    yaws = [e for s in per_scene for e in s["yaw_errors_deg"]]
    return {
        "scenes": len(per_scene),
        "brick_count_mean_abs_error": float(np.mean(np.abs(count_err))) if per_scene else 0.0,
        "brick_count_mean_error": float(np.mean(count_err)) if per_scene else 0.0,
        "brick_count_vs_visible_mean_abs_error": float(np.mean(np.abs(vis_err)))
        if per_scene
        else 0.0,
        "region_count_mean_abs_error": float(
            np.mean([abs(s["perceived_regions"] - s["true_regions"]) for s in per_scene])
        )
        if per_scene
        else 0.0,
        "region_state_accuracy": sum(s["state_hits"] for s in per_scene) / max(n_true_regions, 1),
        "region_state_confusion": confusion,
        "color_accuracy": sum(s["color_hits"] for s in per_scene) / max(matched, 1),
        "size_accuracy": sum(s["size_hits"] for s in per_scene) / max(matched, 1),
        # Sizes perception claims (size_known): how often right, and how many bricks have one.
        "size_known_accuracy": sum(s.get("size_known_hits", 0) for s in per_scene)
        / max(1, n_known),
        "size_known_share": n_known / max(matched, 1),
        "size_known_bricks": n_known,
        "matched_bricks": matched,
        # Bricks whose top face the camera sees whole: claimed and right (unknown: a miss).
        "whole_top_bricks": n_whole,
        "whole_top_claimed_accuracy": sum(s.get("whole_top_claimed_hits", 0)
                                          for s in per_scene) / max(1, n_whole),
        "yaw_error_deg_median": float(np.median(yaws)) if yaws else float("nan"),
        "tracking_id_accuracy": sum(s["ids_kept"] for s in per_scene)
        / max(1, sum(s["tracked_bricks"] for s in per_scene)),
        "per_scene": list(per_scene),
    }


def format_report(result: Mapping[str, Any]) -> str:
    """A short human-readable table of :func:`evaluate`'s result."""
    lines = [
        f"scenes: {result['scenes']}",
        f"brick count |error| (vs all bricks): {result['brick_count_mean_abs_error']:.2f}"
        f"  (signed {result['brick_count_mean_error']:+.2f})",
        f"brick count |error| (vs visible bricks): {result['brick_count_vs_visible_mean_abs_error']:.2f}",
        f"region count |error|: {result['region_count_mean_abs_error']:.2f}",
        f"region state accuracy: {result['region_state_accuracy']:.1%}",
        f"colour accuracy (matched bricks): {result['color_accuracy']:.1%}",
        f"size accuracy (matched bricks of known size): {result['size_known_accuracy']:.1%}"
        f"  (known size: {result['size_known_share']:.1%} of matched bricks, "
        f"{result['size_known_bricks']} of {result['matched_bricks']}; the others are "
        "size-unknown and count neither way)",
        f"size accuracy (matched bricks, best guess where unknown): "
        f"{result['size_accuracy']:.1%}",
        f"size claimed and right (matched bricks whose top face the camera sees whole, "
        f"{result['whole_top_bricks']}): {result['whole_top_claimed_accuracy']:.1%}",
        f"yaw error, isolated 2x4 (median deg): {result['yaw_error_deg_median']:.1f}",
        f"tracking: bricks keeping their id after two are taken and two shifted 1.5 cm: "
        f"{result['tracking_id_accuracy']:.1%}",
        "region state confusion (true -> perceived: count):",
    ]
    for t, row in sorted(result["region_state_confusion"].items()):
        cells = ", ".join(f"{g}: {c}" for g, c in sorted(row.items()))
        lines.append(f"  {t} -> {cells}")
    lines.append("per scene: true/visible/perceived bricks, true/perceived regions, states ok")
    for i, s in enumerate(result["per_scene"]):
        lines.append(
            f"  {i:2d}: {s['true_bricks']}/{s['visible_bricks']}/{s['perceived_bricks']}"
            f"  {s['true_regions']}/{s['perceived_regions']}  {s['state_hits']}/{s['true_regions']}"
        )
    return "\n".join(lines)


def benchmark(
    bricks: Sequence[BrickSpec] | None = None,
    *,
    repeats: int = 20,
    params: Mapping[str, Any] | None = None,
) -> dict[str, float]:
    """Milliseconds per stage of one perception update (render included).

    Stages are means over ``repeats``; ``total`` is the mean, ``total_min``
    and ``total_median`` the best and median run. Default scene: 18 bricks at
    526.3 /m² with 2 piled (the thesis' middle density).
    """
    if bricks is None:
        bricks = default_scenes()[2]
    runs: list[dict[str, float]] = []
    prm = tabletop_params(**(params or {}))
    streams = Streams(0)
    with TabletopWorld(bricks) as world:
        run_pipeline(world.observe(), prm, rng=streams.perception())  # warm-up (imports)
        for _ in range(repeats):
            t0 = time.perf_counter()
            frame = world.observe()
            stages = {"render": (time.perf_counter() - t0) * 1000.0}
            run_pipeline(frame, prm, timings=stages, rng=streams.perception())
            runs.append(stages)
    out = {k: float(np.mean([r.get(k, 0.0) for r in runs])) for k in runs[0]}
    totals = [sum(r.values()) for r in runs]
    out["total"] = float(np.mean(totals))
    # On a shared machine the mean includes other processes' load; the best
    # run is closer to what one free core does.
    out["total_min"] = float(np.min(totals))
    out["total_median"] = float(np.median(totals))
    return out


# --------------------------------------------------------------------------- sweep


def episode(job: Job) -> dict[str, Any]:
    """Build one scene in the task world, perceive it, score it against the truth; the
    perception and the camera's noise draw from the job's streams (``job.seed``,
    ``job.pins``)."""
    streams = Streams(job.seed, job.pins)
    with TabletopWorld(list(job.scene), seed=job.seed, **dict(job.world_params)) as world:
        world.seed_sensor(streams.generator(SENSOR))
        return score_scene(world, job.params, streams)


# Scene sets of the default run: 8 x 12 scenes. One set (12 scenes, ~165 matched bricks)
# moved the size figures by 1-4 points from one base seed to the next.
SETS = 8


def make_jobs(seed: int = 0, params: Mapping[str, Any] | None = None,
              depth_noise: str = noise.DEFAULT, sets: int = 1) -> list[Job]:
    """One job per scene of ``sets`` sets :func:`default_scenes` (base seeds ``seed``,
    ``seed + 1``, ...), its seed derived from the set's base seed and the scene's index
    in it (each scene's perception and camera noise draw their own samples)."""
    jobs: list[Job] = []
    for k in range(sets):
        for i, bricks in enumerate(default_scenes(seed + k)):
            jobs.append(Job(f"scene{len(jobs):02d}",
                            seed=int(np.random.SeedSequence([seed + k, i]).generate_state(1)[0]),
                            scene=tuple(bricks), params=dict(params or {}),
                            world_params={"depth_noise": depth_noise},
                            labels={"scene": len(jobs), "set": k, "bricks": len(bricks)}))
    return jobs


def report(results: Results, out_dir: Path) -> str:
    """``perception.json`` and ``perception.md`` from the results file alone."""
    rows = [r for r in results.rows if r.get("status") != ERROR]
    result = aggregate(rows)
    text = format_report(result)
    if len(rows) < len(results.header.jobs):
        text += (f"\n{len(results.header.jobs) - len(rows)} of {len(results.header.jobs)} "
                 "scenes missing or failed (see results.jsonl)")
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "perception.json").write_text(json.dumps(result, indent=2, default=str) + "\n")
    noise = results.config.get("depth_noise", "none")
    (out_dir / "perception.md").write_text(f"# Perception accuracy\n\nDepth noise: {noise}.\n\n"
                                           "```\n" + text + "\n```\n")
    return text


EXPERIMENT = Experiment("perception", episode=episode, report=report, label="scenes")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="base seed of the first scene set")
    parser.add_argument("--sets", type=int, default=SETS,
                        help=f"scene sets of 12 scenes, base seeds --seed, --seed + 1, ... "
                        f"(default {SETS})")
    parser.add_argument("--out", default="out/perception", help="output directory")
    noise.add_argument(parser)
    engine.add_arguments(parser)


def main(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if args.sets < 1:
        print(f"error: --sets must be at least 1, got {args.sets}", file=sys.stderr)
        return 2
    try:
        results = engine.sweep_from(args, EXPERIMENT,
                                    make_jobs(args.seed, depth_noise=args.depth_noise,
                                              sets=args.sets), out,
                                    {"seed": args.seed, "sets": args.sets,
                                     "depth_noise": args.depth_noise})
    except ValueError as exc:  # an unresumable results file, a missing backend
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(report(results, out))
    print(f"wrote {out / 'results.jsonl'}, {out / 'perception.json'} and "
          f"{out / 'perception.md'}", file=sys.stderr)
    return 1 if results.errors else 0
