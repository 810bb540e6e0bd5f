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
    bt-clutter experiment report docs/results/data/shelf --markdown docs/results/shelf.md

``--markdown PAGE`` also writes a results page from the results file alone: what
the report produces (its figures copied beside the page), under a table of where
the rows came from — the command, the commit, the machine (cores, load average)
and the dates, read from the header's run records
(:mod:`bt_clutter.experiments.provenance`). The page's first line marks it as
generated (:data:`MARKER`), so tests can tell results pages from prose.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from bt_clutter.experiments.engine import draw, environment_note, resolve_experiment
from bt_clutter.experiments.provenance import command_line
from bt_clutter.experiments.results import Results, ResultsError, load

EXIT_INVALID, EXIT_OUTPUT = 2, 3
MARKER = "<!-- bt-clutter results page: generated from a results file; regenerate, do not edit -->"
FIGURES = (".png", ".svg", ".jpg")
_IMAGE = re.compile(r"!\[([^\]]*)\]\(([^)\s]+)\)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", metavar="DIR",
                        help="output directory of a sweep (or its results.jsonl)")
    parser.add_argument("--markdown", metavar="PAGE", default=None,
                        help="also write a results page (Markdown): the report, its figures "
                             "beside PAGE, and the command, commit, machine and dates that "
                             "produced the rows")


def _when(run: Mapping[str, Any]) -> str:
    start, end = run.get("started"), run.get("finished")
    if not start:
        return "not recorded"
    day, _, clock = str(start).rstrip("Z").partition("T")
    if not end:
        return f"{day} {clock} UTC (did not finish)"
    end_day, _, end_clock = str(end).rstrip("Z").partition("T")
    return (f"{day} {clock} to {end_clock} UTC" if end_day == day
            else f"{day} {clock} to {end_day} {end_clock} UTC")


def _load(values: Any) -> str:
    return " / ".join(f"{v:.2f}" for v in values) if isinstance(values, list) else "?"


def provenance_rows(results: Results) -> list[tuple[str, str]]:
    """The page's "where the rows came from" table, one row per invocation field."""
    runs: Sequence[Mapping[str, Any]] = results.header.runs
    done, failed = len(results.rows), len(results.errors)
    rows = [("rows", f"{done} of {len(results.header.jobs)} jobs ({failed} failed)")]
    if not runs:
        return [*rows, ("provenance", "not recorded (a results file written before run "
                                      "records were kept)")]
    for i, run in enumerate(runs):
        tag = "" if len(runs) == 1 else f" ({i + 1} of {len(runs)})"
        commit = run.get("commit")
        commit_text = (f"`{commit}`" + (" with uncommitted changes" if run.get("dirty") else "")
                       if commit else "not a git checkout")
        machine = (f"{run.get('cores', '?')} cores, load average (1 / 5 / 15 min) "
                   f"{_load(run.get('load_start'))} at the start, "
                   f"{_load(run.get('load_end'))} at the end; {run.get('platform', '?')}, "
                   f"Python {run.get('python', '?')}")
        packages = ", ".join(f"{k} {v}" for k, v in (run.get("packages") or {}).items())
        rows += [(f"command{tag}", f"`{run.get('command') or '?'}`"),
                 (f"commit{tag}", commit_text),
                 (f"machine{tag}", machine),
                 (f"packages{tag}", packages or "?"),
                 (f"date{tag}", _when(run))]
        if "jobs_run" in run:
            rows.append((f"jobs run{tag}", str(run["jobs_run"])))
    return rows


def _demote(markdown: str) -> str:
    """Headings one level down (the page has its own title), outside code fences."""
    out, fenced = [], False
    for line in markdown.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
        out.append("#" + line if not fenced and re.match(r"#{1,5} ", line) else line)
    return "\n".join(out)


def _is_markdown(text: str) -> bool:
    return any(line.startswith(("#", "|", "![", "- ", "* ")) for line in text.splitlines())


def render_page(results: Results, body: str, page: Path, *, generated_by: str,
                figures: Sequence[str] = ()) -> str:
    """The results page's Markdown (see the module docstring)."""
    data = Path(os.path.relpath(results.path.resolve(), page.resolve().parent))
    title = f"# Results: {results.experiment}"
    table = ["| | |", "|---|---|"]
    table += [f"| {k} | {v.replace('|', '/')} |" for k, v in provenance_rows(results)]
    table.append(f"| results file | [{data.as_posix()}]({data.as_posix()}) |")
    table.append(f"| page | `{generated_by}` |")
    text = body.strip()
    text = _demote(text) if _is_markdown(text) else f"```text\n{text}\n```"
    extra = [f"![{Path(f).stem}]({f})" for f in figures if f"]({f})" not in text]
    return "\n".join([MARKER, title, "", *table, "", text, "", *extra]).rstrip() + "\n"


def figures_folder(page: Path, results_file: Path) -> Path:
    """Where a page's figures go: the folder of ``page``'s stem beside it, unless the
    results file lies in it (``report out --markdown out.md``), then ``<stem>-figures``."""
    folder = page.with_suffix("")
    if results_file.resolve().is_relative_to(folder.resolve()):
        folder = page.with_name(f"{page.stem}-figures")
    return folder


def write_page(where: str | Path, page: str | Path, generated_by: str | None = None) -> Path:
    """Run the report of ``where``'s results file into a scratch folder and write the
    results page ``page``; figures go to the folder ``page``'s stem beside it
    (:func:`figures_folder`), whose older figures they replace."""
    results = load(where)
    report = resolve_experiment(results).report
    page = Path(page)
    figures_dir = figures_folder(page, Path(results.path))
    with tempfile.TemporaryDirectory(prefix="bt-clutter-report-") as tmp:
        body = report(results, Path(tmp))
        made = sorted(p for p in Path(tmp).rglob("*") if p.suffix.lower() in FIGURES)
        if figures_dir.is_dir():  # the last page's figures; nothing else is removed
            for old in figures_dir.iterdir():
                if old.is_file() and old.suffix.lower() in FIGURES:
                    old.unlink()
        names: dict[str, str] = {}
        for figure in made:
            relative = figure.relative_to(tmp).as_posix()
            figures_dir.mkdir(parents=True, exist_ok=True)
            shutil.copy2(figure, figures_dir / figure.name)
            names[relative] = f"{figures_dir.name}/{figure.name}"

    def relink(match: re.Match[str]) -> str:
        target = match.group(2)
        return f"![{match.group(1)}]({names.get(target, target)})"

    body = _IMAGE.sub(relink, body)
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(render_page(results, body, page, figures=list(names.values()),
                                generated_by=generated_by or command_line()),
                    encoding="utf-8")
    return page


def main(args: argparse.Namespace) -> int:
    try:
        if args.markdown:
            page = write_page(args.dir, args.markdown)
            print(f"wrote {page} from {load(args.dir).path}", file=sys.stderr)
            return 0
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
