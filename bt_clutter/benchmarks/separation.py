"""Benchmark: at what clearance does shelf perception tell two same-coloured objects apart?

Two objects of one colour (a box of ``--box`` kind and a can, catalogue sizes of the
shelf scenes) stand ``--clearances`` cm apart (the exact gap between their
footprints), in two arrangements:

* ``front-behind``: one in front of the other along the camera's depth (x), the back
  one shifted sideways by up to 3 cm;
* ``side-by-side``: next to each other across the view (y).

Each of ``--frames`` frames draws a slightly different pose from ``--seed`` (where on
the shelf, which object comes first, the box's yaw, the sideways shift; drawn
again until the camera sees at least 200 pixels of each, by the segmentation
mask), renders the shelf camera and runs the shelf perception pipeline. A frame *separates* the
pair when perception reports exactly two objects, each centred on a different one
of them. Prints the separated fraction per clearance and arrangement, and the
smallest clearance from which every listed clearance separates in at least 99 %
of frames in both arrangements (the planner's minimum placement clearance)::

    bt-clutter bench separation --frames 100
    bt-clutter bench separation --frames 20 --clearances 2 --misses   # and why frames miss
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

ARRANGEMENTS = ("front-behind", "side-by-side")
CLEARANCES_CM = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
BOX_KINDS = ("tea_box", "juice_box")
COLOR = "blue"
REQUIRED = 0.99
MATCH_MARGIN = 0.015  # a perceived box's centre this far outside a footprint still counts
MIN_VISIBLE = 200  # pixels of each object in view, or the frame's pose is drawn again
# The pipeline without its same-colour split (colour clustering and fragment merging only).
WITHOUT_SPLIT = {"split_gap": 1.0, "split_step": 1.0, "max_object_length": 10.0,
                 "sliver_points": 0}


def exact_gap(a: Any, b: Any) -> float:
    """The horizontal gap between two footprints (box or cylinder ``ShelfObjectSpec``),
    exact for box-cylinder and cylinder-cylinder pairs; negative when they overlap
    (the penetration depth only for cylinder pairs)."""
    if a.shape == "cylinder" and b.shape == "cylinder":
        return float(math.hypot(a.x - b.x, a.y - b.y) - (a.size[0] + b.size[0]) / 2.0)
    if a.shape == "cylinder":
        a, b = b, a
    if b.shape != "cylinder":
        from bt_clutter.sim.shelf_scenes import footprint_gap

        return footprint_gap(a, b)
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    dx, dy = b.x - a.x, b.y - a.y
    local = (c * dx + s * dy, -s * dx + c * dy)
    hx, hy = a.size[0] / 2.0, a.size[1] / 2.0
    ox, oy = abs(local[0]) - hx, abs(local[1]) - hy
    outside = math.hypot(max(ox, 0.0), max(oy, 0.0))
    inside = min(max(ox, oy), 0.0)
    return outside + inside - b.size[0] / 2.0


def placement(arrangement: str, clearance: float, seed: int, frame: int,
              box: str = "tea_box", attempt: int = 0) -> list[Any]:
    """The two specs (box and can, in colour :data:`COLOR`) of one frame: first the one
    in front (front-behind) or on the right (side-by-side), ``clearance`` m apart.
    ``attempt``: another draw for the same frame (when one object hid the other)."""
    from bt_clutter.sim.shelf_scenes import make_object

    rng = np.random.default_rng(np.random.SeedSequence(
        [seed, ARRANGEMENTS.index(arrangement), round(clearance * 1e4), frame, attempt]))
    kinds = ["can", box] if rng.random() < 0.5 else [box, "can"]
    yaw = float(rng.uniform(-0.15, 0.15))
    first = make_object(kinds[0], COLOR, 0.0, 0.0, yaw if kinds[0] != "can" else 0.0)
    second = make_object(kinds[1], COLOR, 0.0, 0.0, yaw if kinds[1] != "can" else 0.0)
    hx = first.half_extents_xy()[0]
    x0 = 0.51 + hx + float(rng.uniform(0.0, 0.02))
    y0 = float(rng.uniform(-0.15, 0.15))
    first = replace(first, x=x0, y=y0)
    if arrangement == "front-behind":
        direction, shift = np.array([1.0, 0.0]), np.array([0.0, rng.uniform(-0.03, 0.03)])
    else:
        direction, shift = np.array([0.0, 1.0]), np.array([rng.uniform(-0.01, 0.01), 0.0])
    lo, hi = 0.0, 0.3
    for _ in range(60):  # bisection on the distance along the direction
        mid = (lo + hi) / 2.0
        pos = np.array([x0, y0]) + shift + mid * direction
        if exact_gap(first, replace(second, x=float(pos[0]), y=float(pos[1]))) < clearance:
            lo = mid
        else:
            hi = mid
    pos = np.array([x0, y0]) + shift + hi * direction
    return [first, replace(second, x=float(pos[0]), y=float(pos[1]))]


def separated(objects: Sequence[Any], truth: Sequence[Any]) -> bool:
    """Exactly two perceived boxes (``ObjectBox``), each centred (measured points) within
    :data:`MATCH_MARGIN` of a different true footprint."""
    if len(objects) != len(truth):
        return False

    def on(box: Any, spec: Any) -> bool:
        c = (np.asarray(box.measured_lo) + np.asarray(box.measured_hi)) / 2.0
        hx, hy = spec.half_extents_xy()
        return (abs(c[0] - spec.x) <= hx + MATCH_MARGIN
                and abs(c[1] - spec.y) <= hy + MATCH_MARGIN)

    a, b = objects
    return (on(a, truth[0]) and on(b, truth[1])) or (on(a, truth[1]) and on(b, truth[0]))


def smallest_separating(table: dict[tuple[str, float], float],
                        required: float = REQUIRED) -> float | None:
    """The smallest clearance from which every clearance of ``table`` (keys:
    (arrangement, clearance), values: separated fraction) reaches ``required`` in every
    arrangement; None if the largest does not."""
    clearances = sorted({c for _, c in table})
    best = None
    for c in reversed(clearances):
        if all(v >= required for (_, cc), v in table.items() if cc == c):
            best = c
        else:
            break
    return best


def describe_miss(arrangement: str, cm: float, frame: int, objects: Sequence[Any],
                  truth: Sequence[Any]) -> str:
    """One line on a frame that did not separate: what stood where, and what perception
    reported (count, and each box's measured centre, extent and point count): a merge
    reports one object, an over-split three, a lost object one on a single footprint."""
    kind = {0: "nothing", 1: "merged or lost"}.get(len(objects), "over-split"
                                                   if len(objects) > 2 else "misplaced")
    stood = ", ".join(f"{o.kind} at ({o.x:.3f}, {o.y:.3f})" for o in truth)
    seen = "; ".join(
        f"({(o.measured_lo[0] + o.measured_hi[0]) / 2:.3f}, "
        f"{(o.measured_lo[1] + o.measured_hi[1]) / 2:.3f}) "
        f"{(o.measured_hi[0] - o.measured_lo[0]) * 100:.1f} x "
        f"{(o.measured_hi[1] - o.measured_lo[1]) * 100:.1f} cm, {o.points} px"
        for o in objects)
    return f"{arrangement} {cm:.1f} cm frame {frame}: {kind}; {stood}; perceived {seen}"


def measure(arrangements: Sequence[str], clearances_cm: Sequence[float], frames: int,
            seed: int, box: str, split: bool = True, depth_noise: str = "none",
            misses: list[str] | None = None) -> dict[tuple[str, float], float]:
    """Separated fraction per (arrangement, clearance in cm): renders and perceives
    (``split=False``: with :data:`WITHOUT_SPLIT`; ``depth_noise``: the camera's model,
    :mod:`bt_clutter.sim.depth_noise`). ``misses``: gets a line (:func:`describe_miss`)
    per frame that did not separate."""
    from bt_clutter.perception.shelf import perceive, shelf_params
    from bt_clutter.sim.shelf import ShelfWorld
    from bt_clutter.sim.shelf_scenes import make_object, make_target

    start = placement(arrangements[0], clearances_cm[0] / 100.0, seed, 0, box)
    kinds = sorted(o.kind for o in start)
    specs = [make_object(kinds[0], COLOR, 0.5, -0.3), make_object(kinds[1], COLOR, 0.5, 0.3),
             make_target(0.74, 0.3)]  # the target far in a back corner, apart from the pair
    table: dict[tuple[str, float], float] = {}
    prm = shelf_params(**({} if split else WITHOUT_SPLIT))
    with ShelfWorld(specs, seed=seed, settle_time=0.0, depth_noise=depth_noise) as world:
        for arrangement in arrangements:
            for cm in clearances_cm:
                hits = 0
                for f in range(frames):
                    for attempt in range(50):  # until both show (ground truth, for the set-up)
                        pair = placement(arrangement, cm / 100.0, seed, f, box, attempt)
                        for spec in pair:
                            world.teleport_object(kinds.index(spec.kind), spec.x, spec.y,
                                                  spec.yaw)
                        seg = world.truth_render()[1] & ((1 << 24) - 1)
                        bodies = [world.truth_body_ids()[kinds.index(o.kind)] for o in pair]
                        if all(np.count_nonzero(seg == b) >= MIN_VISIBLE for b in bodies):
                            break
                    rng = np.random.default_rng([seed, f])
                    belief = perceive(world.observe(), rng=rng, **prm)
                    ok = separated(belief.objects, pair)
                    hits += ok
                    if not ok and misses is not None:
                        misses.append(describe_miss(arrangement, cm, f, belief.objects, pair))
                table[(arrangement, cm)] = hits / frames
    return table


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--frames", type=int, default=100, help="frames per clearance and "
                        "arrangement (default 100)")
    parser.add_argument("--clearances", type=float, nargs="+", default=list(CLEARANCES_CM),
                        help="clearances in cm (default 0.5 1 1.5 2 2.5 3)")
    parser.add_argument("--arrangements", nargs="+", default=list(ARRANGEMENTS),
                        choices=ARRANGEMENTS)
    parser.add_argument("--box", nargs="+", default=list(BOX_KINDS), choices=BOX_KINDS,
                        help="the box kind paired with the can (default: each of tea_box, "
                             "juice_box)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--depth-noise", choices=("none", "kinect"), default="kinect",
                        help="the camera's depth noise (default kinect, as in the experiments)")
    parser.add_argument("--without-split", action="store_true",
                        help="perception without its same-colour split, for comparison")
    parser.add_argument("--misses", action="store_true",
                        help="print each frame that did not separate: the pair's poses and "
                             "what perception reported (merge, over-split, lost object)")


def main(args: argparse.Namespace) -> int:
    overall: dict[tuple[str, float], float] = {}
    for box in args.box:
        misses: list[str] = []
        table = measure(args.arrangements, args.clearances, args.frames, args.seed, box,
                        split=not args.without_split, depth_noise=args.depth_noise,
                        misses=misses)
        print(f"{box} and can, both {COLOR}; {args.frames} frames per cell, seed {args.seed}, "
              f"depth noise {args.depth_noise}"
              + (", perception without its split" if args.without_split else "")
              + ": frames in which perception reports the two objects")
        print("clearance | " + " | ".join(args.arrangements))
        for cm in args.clearances:
            cells = [f"{table[(a, cm)] * 100:5.1f} %" for a in args.arrangements]
            print(f"{cm:6.1f} cm | " + " | ".join(cells))
        best = smallest_separating(table)
        print(f"  smallest clearance separated in >= {REQUIRED * 100:.0f} %: "
              + (f"{best:.1f} cm" if best is not None else "none of these") + "\n")
        if args.misses:
            print(f"frames that did not separate ({box}):")
            for line in misses:
                print("  " + line)
            print()
        for (a, cm), v in table.items():
            overall[(f"{box}/{a}", cm)] = v
    if len(args.box) > 1:
        best = smallest_separating(overall)
        print(f"every box kind and arrangement separated in >= {REQUIRED * 100:.0f} % from: "
              + (f"{best:.1f} cm" if best is not None else "none of these clearances"))
    return 0
