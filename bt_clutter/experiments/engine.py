"""The experiment engine: seeded jobs, a backend that runs them, a results file that survives.

Every ``bt-clutter experiment`` command is three module-level pieces:

* **jobs** -- a list of :class:`Job`: plain, seeded, self-describing data (tree,
  scene, tree and world parameters, seed, and the ``labels`` the report groups
  by), each with an ``id`` that is unique in the sweep and stable across runs;
* **an episode** -- ``episode(job) -> dict``: runs one job and returns a flat
  row; pure in the sense that the job alone fixes the row (same seed, same
  row, in whatever process it runs);
* **a report** -- ``report(results, out_dir) -> str``: tables and figures
  computed from the results file alone, returned as Markdown, so
  ``bt-clutter experiment report DIR`` redraws them without rerunning.

:func:`run_sweep` runs the jobs on a backend (:mod:`~bt_clutter.experiments.backends`:
local processes or Ray), appends each finished row to ``DIR/results.jsonl`` at
once (:mod:`~bt_clutter.experiments.results`), skips finished jobs with
``resume=True``, records a job that raises as an error row and goes on, shows
progress, and returns the rows in job order::

    EXPERIMENT = Experiment("demo", episode=episode, report=report)
    jobs = [Job(f"seed{s}", seed=s, tree="explore") for s in range(10)]
    results = run_sweep(EXPERIMENT, jobs, "out/demo", config={"seeds": 10},
                        backend=LocalBackend(workers=2))
    print(EXPERIMENT.report(results, results.directory))

Every row has ``job`` (the id), the job's labels, the episode's columns,
``status`` (the episode's, default ``ok``; ``error`` when it raised), ``error``
(``""`` or ``Type: message``) and ``wall_time_s``. The engine's guarantees and
the CLI options are documented in ``docs/experiments.md``.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bt_clutter.experiments import provenance
from bt_clutter.experiments.backends import Backend, BackendError, LocalBackend, make_backend
from bt_clutter.experiments.progress import SweepProgress
from bt_clutter.experiments.results import (
    FILENAME,
    Header,
    Results,
    ResultsError,
    ResultsFile,
    load,
    plain,
)

Row = dict[str, Any]
ERROR = "error"
# An episode that ends "interrupted" (a tree halted by Ctrl-C) did not finish:
# it is not recorded, and runs again on --resume.
INTERRUPTED = "interrupted"


@dataclass(frozen=True)
class Job:
    """One seeded episode, described by plain data (picklable, no open resources)."""

    id: str  # unique in the sweep, stable across runs: the key --resume skips by
    seed: int  # fixes every random choice of the episode
    tree: str | None = None  # tree file or shipped tree name (None: no tree, e.g. perception)
    scene: Any = None  # scene / grid: file, shipped name, or data (bricks, generator args)
    params: Mapping[str, Any] = field(default_factory=dict)  # tree parameters
    world_params: Mapping[str, Any] = field(default_factory=dict)
    max_ticks: int | None = None  # tick limit of a tree run (None: the runner's)
    labels: Mapping[str, Any] = field(default_factory=dict)  # leading columns of the row


Episode = Callable[[Job], Row]


@dataclass(frozen=True)
class Experiment:
    """What the engine needs to know about an experiment besides its jobs."""

    name: str  # "sorting": the results header names it
    episode: Episode  # module-level (pickled by reference into worker processes)
    report: Callable[[Results, Path], str]  # module-level: `experiment report DIR` imports it
    wall_clock: tuple[str, ...] = ("wall_time_s",)  # columns that differ between equal runs
    label: str = "episodes"  # what the progress line counts


class SweepError(ValueError):
    """A sweep that cannot start: bad jobs, a results file it may not resume, a backend."""


# --------------------------------------------------------------------------- rows


def error_row(job: Job, message: str, wall_time_s: float = 0.0, trace: str = "") -> Row:
    """The row of a job that raised (or whose worker died)."""
    return plain({"job": job.id, **job.labels, "status": ERROR, "error": message[:300],
                  "traceback": trace[-2000:], "wall_time_s": wall_time_s})


def execute(episode: Episode, job: Job) -> Row:
    """Run one job: its row, or an error row when the episode raised. Runs in the worker."""
    start = time.perf_counter()
    try:
        produced = episode(job)
    except Exception as exc:  # one broken episode must not lose the sweep
        return error_row(job, f"{type(exc).__name__}: {exc}", time.perf_counter() - start,
                         traceback.format_exc(limit=6))
    row: Row = {"job": job.id, **job.labels, **produced}
    row.setdefault("status", "ok")
    row.setdefault("error", "")
    row.setdefault("wall_time_s", time.perf_counter() - start)
    return plain(row)


def comparable(rows: Sequence[Mapping[str, Any]], wall_clock: Sequence[str]) -> list[Row]:
    """Rows without their wall-clock columns: what must be equal between equal sweeps."""
    return [{k: v for k, v in r.items() if k not in wall_clock} for r in rows]


def _import_path(fn: Callable[..., Any]) -> str:
    path = f"{fn.__module__}:{fn.__qualname__}"
    if "<" in fn.__qualname__:
        raise SweepError(f"the report function {path} must be defined at module level")
    return path


def import_report(path: str) -> Callable[[Results, Path], str]:
    """The report function a results header names (``module:function``)."""
    module, _, name = path.partition(":")
    try:
        target: Any = importlib.import_module(module)
        for part in name.split("."):
            target = getattr(target, part)
    except (ImportError, AttributeError) as exc:
        raise ResultsError(f"cannot import the report function {path!r}: {exc}") from None
    return target


# --------------------------------------------------------------------------- sweeps


@contextmanager
def _sigterm_stops() -> Iterator[None]:
    """SIGTERM stops a sweep like Ctrl-C (the rows written so far are kept)."""

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, stop)
    except ValueError:  # not the main thread
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def check_resumable(out_dir: str | Path, experiment: str, config: Mapping[str, Any]) -> None:
    """Raise :class:`SweepError` unless ``out_dir``'s results (if any) were written by
    ``experiment`` with ``config``. Call it before preparing jobs with side effects
    (scene files); :func:`run_sweep` checks again."""
    path = Path(out_dir) / FILENAME
    if not path.exists():
        return
    old = load(path).header
    if old.experiment != experiment:
        raise SweepError(f"{path}: holds the {old.experiment!r} experiment, not "
                         f"{experiment!r}; use another --out or drop --resume")
    new_config = plain(config)
    if dict(old.config) != new_config:
        keys = sorted(set(old.config) | set(new_config))
        diff = ", ".join(f"{k}: {old.config.get(k)!r} then, {new_config.get(k)!r} now"
                         for k in keys if old.config.get(k) != new_config.get(k))
        raise SweepError(f"{path}: written with other options ({diff}); resume with "
                         "the same options, or drop --resume to start over")


def run_sweep(experiment: Experiment, jobs: Sequence[Job], out_dir: str | Path, *,
              config: Mapping[str, Any], backend: Backend | None = None,
              resume: bool = False, progress: bool = True,
              command: str | None = None) -> Results:
    """Run ``jobs`` on ``backend`` (default: one local worker process) into
    ``out_dir/results.jsonl``; return every job's row in job order.

    ``config`` holds the options that define the jobs (JSON data); it is stored
    in the header and ``resume=True`` refuses a file written with another one.
    With ``resume=True`` finished jobs are skipped; jobs recorded as errors run
    again. Ctrl-C or SIGTERM stops the sweep (``KeyboardInterrupt`` propagates)
    and keeps every row already written. The header records this invocation
    (``command``, default ``sys.argv``; the commit, the machine, the dates:
    :mod:`~bt_clutter.experiments.provenance`) after those of earlier ones."""
    ids = [job.id for job in jobs]
    twice = sorted(i for i, n in Counter(ids).items() if n > 1)
    if twice:
        raise SweepError(f"job ids must be unique; repeated: {', '.join(twice[:5])}")
    backend = backend if backend is not None else LocalBackend(1)
    path = Path(out_dir) / FILENAME
    this_run = provenance.collect(command)
    earlier: list[Mapping[str, Any]] = []
    kept: dict[str, Row] = {}
    if resume and path.exists():
        check_resumable(out_dir, experiment.name, config)
        previous = load(path)
        earlier = list(previous.header.runs)
        wanted = set(ids)
        kept = {r["job"]: r for r in previous.rows if r["job"] in wanted}
    header = Header(experiment.name, _import_path(experiment.report), config, ids,
                    [*earlier, this_run])
    if resume and path.exists():
        out = ResultsFile.reopen(Results(path, header, list(kept.values())))
    else:
        if path.exists():
            print(f"note: starting over; {path} is replaced (--resume continues it)",
                  file=sys.stderr)
        out = ResultsFile.create(path, header)
    finished = {i for i, r in kept.items() if r.get("status") != ERROR}
    todo = [job for job in jobs if job.id not in finished]
    bar = SweepProgress(len(jobs), f"{experiment.name} {experiment.label}",
                        done=len(finished), enabled=progress)
    try:
        with out, _sigterm_stops(), bar:
            for _, row in backend.run(execute, experiment.episode, todo, error_row):
                if row.get("status") == INTERRUPTED:
                    continue
                out.append(row)
                kept[row["job"]] = row
                bar.advance(failed=row.get("status") == ERROR, note=str(row["job"]))
            rows = [kept[i] for i in ids if i in kept]
            header = Header(header.experiment, header.report, header.config, header.jobs,
                            [*earlier, provenance.finish(this_run, len(todo))])
            out.compact(header, rows)
    except KeyboardInterrupt:
        done = sum(1 for r in kept.values() if r.get("status") != ERROR)
        print(f"stopped: {done} of {len(jobs)} jobs recorded in {path}; continue with the "
              "same command and --resume", file=sys.stderr)
        raise
    return Results(path, header, rows)


def redraw(where: str | Path) -> tuple[Results, str]:
    """Load a results file (or directory) and run its report: ``(results, markdown)``."""
    results = load(where)
    report = import_report(results.header.report)
    return results, report(results, results.directory)


# --------------------------------------------------------------------------- CLI


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The sweep options every experiment command shares."""
    group = parser.add_argument_group("sweep (see docs/experiments.md)")
    group.add_argument("--workers", type=int, default=1,
                       help="parallel episodes: local processes, or the CPUs of a local Ray "
                            "(default 1)")
    group.add_argument("--backend", choices=("local", "ray"), default="local",
                       help="local processes (default) or Ray tasks (pip install 'bt-clutter[ray]')")
    group.add_argument("--address", default=None,
                       help="Ray cluster to join: 'auto', HOST:PORT or ray://HOST:PORT "
                            "(default: start a local Ray for the run)")
    group.add_argument("--resume", action="store_true",
                       help="keep the finished jobs of OUT/results.jsonl and run the rest")
    group.add_argument("--no-progress", action="store_true", help="no progress bar")


def backend_from(args: argparse.Namespace) -> Backend:
    """The backend the sweep options name (:class:`BackendError` when it cannot run)."""
    return make_backend(args.backend, workers=args.workers, address=args.address)


def sweep_from(args: argparse.Namespace, experiment: Experiment, jobs: Sequence[Job],
               out_dir: str | Path, config: Mapping[str, Any]) -> Results:
    """:func:`run_sweep` with the sweep options of ``args``."""
    return run_sweep(experiment, jobs, out_dir, config=config, backend=backend_from(args),
                     resume=args.resume, progress=not args.no_progress)


__all__ = ["BackendError", "Episode", "Experiment", "Job", "Results", "ResultsError",
           "SweepError", "add_arguments", "backend_from", "check_resumable", "comparable",
           "error_row", "execute",
           "load", "redraw", "run_sweep", "sweep_from"]
