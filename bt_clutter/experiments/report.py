"""``bt-clutter experiment report DIR``: redraw a sweep's tables and figures without rerunning.

The results file names its experiment's report function in its header
(:mod:`bt_clutter.experiments.results`), so this command works for every
experiment, finished or stopped midway (the report says how many jobs are
missing), and for plugins' experiments too.

    bt-clutter experiment report out/sorting
"""

from __future__ import annotations

import argparse
import sys

from bt_clutter.experiments.engine import redraw
from bt_clutter.experiments.results import ResultsError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", metavar="DIR",
                        help="output directory of a sweep (or its results.jsonl)")


def main(args: argparse.Namespace) -> int:
    try:
        results, markdown = redraw(args.dir)
    except ResultsError as exc:  # its message starts with FILE[:LINE:COL]
        print(exc, file=sys.stderr)
        return 2
    print(markdown)
    done = len(results.rows)
    print(f"{results.experiment}: {done} of {len(results.header.jobs)} jobs from "
          f"{results.path} ({len(results.errors)} failed); tables and figures rewritten in "
          f"{results.directory}", file=sys.stderr)
    return 0
