"""``bt-clutter experiment report DIR``: redraw a sweep's tables and figures without rerunning.

The results file names its experiment (:mod:`bt_clutter.experiments.results`);
the report is that experiment's, found by its registered name
(:mod:`bt_clutter.experiments.catalog`), never a function the file names. It
works for every experiment, finished or stopped midway (the report says how
many jobs are missing), and for plugins' registered experiments too.

Exit status: 0 redrawn; 2 a results file at fault (``FILE:LINE:COL: message``:
missing, unreadable, not a results file, a malformed row, an unknown
experiment or a report it does not name); 3 the tables and figures could not
be written (a full disk).

    bt-clutter experiment report out/sorting
"""

from __future__ import annotations

import argparse
import sys

from bt_clutter.experiments.engine import draw, environment_note
from bt_clutter.experiments.results import ResultsError, load

EXIT_INVALID, EXIT_OUTPUT = 2, 3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", metavar="DIR",
                        help="output directory of a sweep (or its results.jsonl)")


def main(args: argparse.Namespace) -> int:
    try:
        results = load(args.dir)
        for warning in results.warnings:
            print(warning, file=sys.stderr)
        markdown = draw(results)
    except ResultsError as exc:  # its message starts with FILE[:LINE:COL]
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:
        print(f"error: cannot write the report: {exc.strerror or exc}"
              + (f" ({exc.filename})" if exc.filename else ""), file=sys.stderr)
        return EXIT_OUTPUT
    print(markdown)
    done = len(results.rows)
    note = environment_note(results)
    if note:
        print(note, file=sys.stderr)
    print(f"{results.experiment}: {done} of {len(results.header.jobs)} jobs from "
          f"{results.path} ({len(results.errors)} failed); tables and figures rewritten in "
          f"{results.directory}", file=sys.stderr)
    return 0
