"""``bt-clutter experiment perception``: perception accuracy against ground truth.

Renders generated scenes (a sparse one and the thesis' three densities,
several seeds), runs the tabletop pipeline on the depth and colour only, and
scores it with the segmentation mask and true poses: brick-count error,
region-count error, region-state accuracy (with a confusion table), colour,
size and yaw accuracy. Writes ``perception.json`` and ``perception.md``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="base seed of the scene set")
    parser.add_argument("--out", default="out/perception", help="output directory")


def main(args: argparse.Namespace) -> int:
    from bt_clutter.perception.evaluate import default_scenes, evaluate, format_report

    result = evaluate(default_scenes(args.seed))
    report = format_report(result)
    print(report)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "perception.json").write_text(json.dumps(result, indent=2, default=str) + "\n")
    (out / "perception.md").write_text("# Perception accuracy\n\n```\n" + report + "\n```\n")
    print(f"wrote {out / 'perception.json'} and {out / 'perception.md'}")
    return 0
