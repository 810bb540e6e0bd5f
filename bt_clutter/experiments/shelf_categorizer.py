"""The shelf categorizer's confusion matrix: ``bt-clutter experiment shelf-categorizer``.

How ``shelf_contextual.categorize`` was measured: ``--scenes`` categorized shelf scenes
(:func:`bt_clutter.sim.shelf_categories.categorized_scene`, seeds disjoint
from the contextual experiment's), each rendered once by the head camera in
pybullet and perceived by the contextual pipeline (voxel belief -> cells,
per-object features); every object the categorizer may be asked about (the
visible ones: nothing perceived in front of it in its column, the target
excluded) is classified by :func:`bt_clutter.primitives.shelf_categorize.classify`
and compared with the true category of the simulated object nearest the
perceived box's centre (ground truth, used for the measurement only). Rows:
true category; columns: the categorizer's answer.

    bt-clutter experiment shelf-categorizer --scenes 40
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import numpy as np

SEED_BASE = 1_000_003  # scene seeds of the measurement: disjoint from the experiments' (< 2^31)


def measure(scenes: int = 40, seed: int = 0, columns: int = 4, rows: int = 2,
            objects: int = 6) -> tuple[list[str], np.ndarray, list[dict[str, Any]]]:
    """``(categories, confusion[true, said], samples)`` over ``scenes`` rendered scenes."""
    from bt_clutter.cooccurrence.context_file import default_context
    from bt_clutter.perception.contextual import contextual_perception
    from bt_clutter.primitives.shelf_categorize import classify, scores
    from bt_clutter.sim.shelf_categories import make_contextual_shelf

    model = default_context()
    cats = list(model.categories)
    confusion = np.zeros((len(cats), len(cats)), dtype=np.int64)
    samples: list[dict[str, Any]] = []
    for k in range(scenes):
        world = make_contextual_shelf(None, SEED_BASE + 7919 * k + seed, columns=columns,
                                      rows=rows, objects=objects, depth=1)
        try:
            belief = contextual_perception(world.observe(), None)
            truth = [o for o in world.truth_objects() if not o.target]
            state = belief.state
            for i in state.visible_objects():
                label = state.occupants[i]
                if label == state.target_label:
                    continue
                box = belief.boxes[label]
                true = min(truth, key=lambda o: float(np.hypot(o.x - box.center[0],
                                                               o.y - box.center[1])))
                said = classify(belief.features(label), cats)
                confusion[cats.index(true.category), cats.index(said)] += 1
                f = belief.features(label)
                sc = sorted(scores(f, cats).values())
                samples.append({"scene": k, "cell": list(state.cell(i)), "true": true.category,
                                "said": said, "color": true.color, "width": f.width,
                                "height": f.height, "roundness": f.roundness,
                                "margin": sc[1] - sc[0]})
        finally:
            world.close()
    return cats, confusion, samples


def format_confusion(cats: Sequence[str], confusion: np.ndarray) -> str:
    from bt_clutter.experiments.stats import markdown_table

    total = int(confusion.sum())
    right = int(np.trace(confusion))
    rows = [[c, *[int(v) for v in confusion[i]],
             f"{confusion[i, i] / max(1, confusion[i].sum()):.2f}"] for i, c in enumerate(cats)]
    text = markdown_table(["true \\ said", *cats, "recall"], rows)
    return text + f"\n\naccuracy {right}/{total} = {right / max(1, total):.3f}\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=int, default=40, help="rendered scenes (default 40)")
    parser.add_argument("--seed", type=int, default=0, help="offset of the scene seeds")
    parser.add_argument("--verbose", action="store_true", help="print every misclassification")


def main(args: argparse.Namespace) -> int:
    cats, confusion, samples = measure(args.scenes, args.seed)
    print(f"shelf_contextual.categorize on {args.scenes} rendered scenes (4 x 2 cells, 6 objects), "
          f"{len(samples)} visible objects:\n")
    print(format_confusion(cats, confusion))
    if samples:
        margins = np.array([s["margin"] for s in samples])
        print(f"score margin (second-best minus best category; one unit is one scaled "
              f"feature difference squared): min {margins.min():.1f}, 5th percentile "
              f"{np.percentile(margins, 5):.1f}, median {np.median(margins):.1f}")
    if args.verbose:
        for s in samples:
            if s["true"] != s["said"]:
                print(s)
    return 0
