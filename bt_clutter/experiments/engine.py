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
import os
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any, NoReturn

from bt_clutter import environment
from bt_clutter.experiments import catalog, provenance
from bt_clutter.experiments.backends import Backend, BackendError, LocalBackend, make_backend
from bt_clutter.experiments.progress import SweepProgress
from bt_clutter.experiments.results import (
    FILENAME,
    Header,
    Results,
    ResultsError,
    ResultsFile,
    ResultsWriteError,
    load,
    plain,
    results_path,
)
from bt_clutter.seeds import parse_pins

Row = dict[str, Any]
ERROR = "error"
# An episode that ends "interrupted" (a tree halted by Ctrl-C) did not finish:
# it is not recorded, and runs again on --resume.
INTERRUPTED = "interrupted"
# Every row names the environment it came from (``env``, an id of
# bt_clutter.environment); the worker sends the description along under this
# key, which the engine moves into the header before the row is written.
ENV = "env"
_ENV_DESCRIPTION = "_environment"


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
    # Random streams fixed for the episode (bt_clutter.seeds.parse_pins; ``--pin``).
    pins: Mapping[str, Any] = field(default_factory=dict)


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


def execute(episode: Episode, job: Job, driver_env: str | None = None) -> Row:
    """Run one job: its row, or an error row when the episode raised. Runs in the worker.

    The row names this process's environment (``env``); when that differs from
    ``driver_env`` (a Ray node set up apart) it also carries the description, for
    the driver to put in the header."""
    start = time.perf_counter()
    try:
        produced = episode(job)
    except Exception as exc:  # one broken episode must not lose the sweep
        row = error_row(job, f"{type(exc).__name__}: {exc}", time.perf_counter() - start,
                        traceback.format_exc(limit=6))
    else:
        row = {"job": job.id, **job.labels, **produced}
        row.setdefault("status", "ok")
        row.setdefault("error", "")
        row.setdefault("wall_time_s", time.perf_counter() - start)
        row = plain(row)
    row[ENV] = environment.current_id()
    if driver_env is not None and row[ENV] != driver_env:
        row[_ENV_DESCRIPTION] = environment.describe()
    return row


def comparable(rows: Sequence[Mapping[str, Any]], wall_clock: Sequence[str]) -> list[Row]:
    """Rows without their wall-clock columns: what must be equal between equal sweeps
    (in one environment: ``env`` is kept)."""
    return [{k: v for k, v in r.items() if k not in wall_clock} for r in rows]


def _import_path(fn: Callable[..., Any]) -> str:
    path = f"{fn.__module__}:{fn.__qualname__}"
    if "<" in fn.__qualname__:
        raise SweepError(f"the report function {path} must be defined at module level")
    return path


def check_output_dir(out_dir: str | Path) -> None:
    """Raise :class:`SweepError` unless files can be created in ``out_dir`` (created if
    missing): checked before any job runs, so a sweep is not lost to its output path."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {out}: exists and is not a directory")
    if (out / FILENAME).is_dir():
        raise SweepError(f"--out {out}: {out / FILENAME} is a directory, not a results file")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-check-", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise SweepError(f"--out {out}: cannot write there ({exc.strerror})") from None


def _report_position(line: str, key: str) -> int:
    found = line.find(f'"{key}"')
    return found + 1 if found >= 0 else 1


def resolve_experiment(results: Results) -> Experiment:
    """The registered experiment that reports ``results``: found by the header's
    ``experiment`` name; its ``report`` field is checked, never imported. An old
    header whose name is unknown but whose ``report`` lives in a registered
    experiment's module resolves to that experiment."""
    header, path = results.header, results.path
    first = path.read_bytes().split(b"\n", 1)[0].decode("utf-8", "replace")
    report_module = header.report.partition(":")[0] if header.report else ""
    registered = catalog.modules()
    name = header.experiment
    if name not in registered and report_module and catalog.by_module(report_module):
        name = catalog.by_module(report_module) or name
    if name not in registered:
        raise ResultsError(
            f"{path}:1:{_report_position(first, 'experiment')}: unknown experiment "
            f"{header.experiment!r}: a results file is reported by its experiment's registered "
            f"name ({', '.join(catalog.names())}), never by code it names")
    try:
        experiment: Experiment = catalog.resolve(name)
    except (catalog.UnknownExperiment, ImportError) as exc:
        raise ResultsError(f"{path}:1:{_report_position(first, 'experiment')}: {exc}") from None
    allowed = {registered[name], experiment.report.__module__}
    if report_module and report_module not in allowed:
        raise ResultsError(
            f"{path}:1:{_report_position(first, 'report')}: the header names the report "
            f"{header.report!r}, which is not the report of the registered experiment "
            f"{name!r} ({registered[name]}); refused: a results file is data, never code")
    return experiment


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


@contextmanager
def _closed_after(iterator: Iterator[Any]) -> Iterator[Iterator[Any]]:
    """Close a backend's generator however the loop over it ends, so its workers are
    stopped at once (a write error, Ctrl-C), not when it is garbage collected."""
    try:
        yield iterator
    finally:
        close = getattr(iterator, "close", None)
        if callable(close):
            close()


def check_resumable(out_dir: str | Path, experiment: str, config: Mapping[str, Any]) -> None:
    """Raise :class:`SweepError` unless ``out_dir``'s results (if any) were written by
    ``experiment`` with ``config``. Call it before preparing jobs with side effects
    (scene files); :func:`run_sweep` checks again."""
    path = Path(out_dir) / FILENAME
    if not path.exists():
        return
    old = load(path, repair=True).header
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


def _warn(messages: Sequence[str]) -> None:
    for message in messages:
        print(message, file=sys.stderr)


def environment_note(results: Results) -> str | None:
    """A note when the rows come from more than one environment (or some from an
    unrecorded one); None when they all come from one."""
    rows = [r for r in results.rows if r.get("status") != ERROR]
    counts = Counter(str(r.get(ENV)) if r.get(ENV) else "" for r in rows)
    if len(counts) <= 1:
        return None
    known = results.header.environments
    parts = []
    for env, n in counts.most_common():
        if not env:
            parts.append(f"{n} rows record no environment (an older bt-clutter)")
        elif env in known:
            parts.append(f"{n} rows from {env} ({environment.summary_line(known[env])})")
        else:
            parts.append(f"{n} rows from {env} (not described in the header)")
    described = [known[e] for e in counts if e in known]
    differ = environment.differences(described) if len(described) > 1 else []
    return (f"note: the rows come from {len(counts)} environments; figures may differ "
            f"between them: " + "; ".join(parts)
            + (f". Differences: {', '.join(differ)}" if differ else ""))


def run_sweep(experiment: Experiment, jobs: Sequence[Job], out_dir: str | Path, *,
              config: Mapping[str, Any], backend: Backend | None = None,
              resume: bool = False, progress: bool = True,
              command: str | None = None) -> Results:
    """Run ``jobs`` on ``backend`` (default: one local worker process) into
    ``out_dir/results.jsonl``; return every job's row in job order.

    ``config`` holds the options that define the jobs (JSON data); it is stored
    in the header and ``resume=True`` refuses a file written with another one.
    With ``resume=True`` finished jobs are skipped; jobs recorded as errors, and
    rows that are malformed or torn (dropped with a warning), run again. Ctrl-C or
    SIGTERM stops the sweep (``KeyboardInterrupt`` propagates) and keeps every row
    already written. A row that cannot be written (a full disk) stops the sweep
    with :class:`~bt_clutter.experiments.results.ResultsWriteError`; the file keeps
    every row before it. The header records this invocation (``command``, default
    ``sys.argv``; the commit, the machine, the dates:
    :mod:`~bt_clutter.experiments.provenance`) after those of earlier ones."""
    ids = [job.id for job in jobs]
    twice = sorted(i for i, n in Counter(ids).items() if n > 1)
    if twice:
        raise SweepError(f"job ids must be unique; repeated: {', '.join(twice[:5])}")
    check_output_dir(out_dir)
    catalog.register(experiment)
    backend = backend if backend is not None else LocalBackend(1)
    path = Path(out_dir) / FILENAME
    environments: dict[str, Any] = {environment.current_id(): environment.describe()}
    this_run = provenance.collect(command)
    earlier: list[Mapping[str, Any]] = []
    kept: dict[str, Row] = {}
    if resume and path.exists():
        check_resumable(out_dir, experiment.name, config)
        wanted = set(ids)
        old = load(path, repair=True)
        _warn(old.warnings)
        environments = {**old.header.environments, **environments}
        earlier = list(old.header.runs)
        kept = {r["job"]: r for r in old.rows if r["job"] in wanted}
    header = Header(experiment.name, _import_path(experiment.report), config, ids, environments,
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

    def stopped(why: str) -> None:
        done = sum(1 for r in kept.values() if r.get("status") != ERROR)
        print(f"{why}: {done} of {len(jobs)} jobs recorded in {path}; continue with the "
              "same command and --resume", file=sys.stderr)

    try:
        call = partial(execute, driver_env=environment.current_id())
        with out, _sigterm_stops(), bar, _closed_after(backend.run(call, experiment.episode, todo,
                                                                  error_row)) as finished_rows:
            for _, row in finished_rows:
                if row.get("status") == INTERRUPTED:
                    continue
                described = row.pop(_ENV_DESCRIPTION, None)
                env = row.get(ENV)
                if isinstance(env, str) and env not in environments and described:
                    # a worker in another environment (a Ray node): say so in the header
                    environments[env] = described
                    header = replace(header, environments=dict(environments))
                    out.compact(header, [kept[i] for i in ids if i in kept])
                out.append(row)
                kept[row["job"]] = row
                bar.advance(failed=row.get("status") == ERROR, note=str(row["job"]))
            rows = [kept[i] for i in ids if i in kept]
            header = Header(header.experiment, header.report, header.config, header.jobs,
                            header.environments,
                            [*earlier, provenance.finish(this_run, len(todo))])
            try:
                out.compact(header, rows)
            except ResultsWriteError as exc:  # every row is in the file, in completion order
                print(f"warning: {exc}; the file keeps every row, in the order the jobs "
                      "finished", file=sys.stderr)
    except KeyboardInterrupt:
        stopped("stopped")
        raise
    except ResultsWriteError:
        stopped("stopped: the results file cannot be written")
        raise
    results = Results(path, header, rows)
    note = environment_note(results)
    if note:
        print(note, file=sys.stderr)
    return results


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    return "a list" if isinstance(value, list) else "an object"


def _misfit(results: Results, exc: Exception) -> str:
    """Where the rows do not fit the report that failed on them: FILE:LINE:COL."""
    path, lines = results.path, results.lines
    text = path.read_bytes().decode("utf-8", "replace").split("\n")
    done = [r for r in results.rows if r.get("status") != ERROR]
    if isinstance(exc, KeyError) and exc.args:
        key = exc.args[0]
        for row in done:
            if key not in row:
                return (f"{path}:{lines.get(row['job'], 1)}:1: the row of job {row['job']!r} has "
                        f"no column {key!r}, which the {results.experiment} report reads")
    # a column whose kind differs from its kind in most rows
    for key in sorted({k for r in done for k in r}):
        kinds = Counter(_kind(r[key]) for r in done if key in r and r[key] is not None)
        if len(kinds) < 2:
            continue
        usual, n = kinds.most_common(1)[0]
        for row in done:
            if key in row and row[key] is not None and _kind(row[key]) != usual:
                number = lines.get(row["job"], 1)
                line = text[number - 1] if number - 1 < len(text) else ""
                return (f"{path}:{number}:{_report_position(line, key)}: column {key!r} is "
                        f"{_kind(row[key])} here, {usual} in {n} other rows; the "
                        f"{results.experiment} report cannot use it")
    return (f"{path}:1:1: the {results.experiment} report cannot use these rows: "
            f"{type(exc).__name__}: {exc}")


def draw(results: Results) -> str:
    """Run the report of ``results``' registered experiment: its Markdown. Rows the
    report cannot use raise :class:`ResultsError` at the first such row; a report
    that cannot write its files raises ``OSError``."""
    experiment = resolve_experiment(results)
    try:
        return experiment.report(results, results.directory)
    except OSError:
        raise
    except Exception as exc:  # rows of the right shape but not what the report needs
        raise ResultsError(_misfit(results, exc)) from None


def redraw(where: str | Path) -> tuple[Results, str]:
    """Load a results file (or directory) and :func:`draw` it: ``(results, markdown)``."""
    results = load(where)
    return results, draw(results)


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
    group.add_argument("--pin", action="append", default=None, metavar="STREAM=N", type=_pin,
                       help="fix a random stream in every episode (bt_clutter.seeds): "
                            "perception=0 --pin nodes=seed replays the randomness before "
                            "the streams; recorded in the results header")


def pinned(jobs: Sequence[Job], pins: Mapping[str, Any]) -> list[Job]:
    """``jobs`` with ``pins`` fixing their random streams (a job's own pins win)."""
    return [replace(job, pins={**pins, **job.pins}) for job in jobs] if pins else list(jobs)


def _pin(text: str) -> str:
    """A ``--pin`` value, checked when the options are parsed."""
    try:
        parse_pins([text])
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def backend_from(args: argparse.Namespace) -> Backend:
    """The backend the sweep options name (:class:`BackendError` when it cannot run)."""
    return make_backend(args.backend, workers=args.workers, address=args.address)


def sweep_from(args: argparse.Namespace, experiment: Experiment, jobs: Sequence[Job],
               out_dir: str | Path, config: Mapping[str, Any]) -> Results:
    """:func:`run_sweep` with the sweep options of ``args`` (``--pin`` fixes random
    streams of every job and joins the config)."""
    pins = parse_pins(getattr(args, "pin", None))
    if pins:
        jobs, config = pinned(jobs, pins), {**config, "pins": pins}
    return run_sweep(experiment, jobs, out_dir, config=config, backend=backend_from(args),
                     resume=args.resume, progress=not args.no_progress)


def main_from(args: argparse.Namespace, experiment: Experiment, jobs: Sequence[Job],
              out_dir: str | Path, config: Mapping[str, Any], wrote: str) -> int:
    """An experiment command's run: the sweep with ``args``' options, its report printed,
    then ``wrote`` (the files besides the results file) on stderr. Exit status 2 when
    the sweep cannot run (an unresumable results file, a missing backend), 1 when a job
    failed, else 0."""
    out = Path(out_dir)
    try:
        results = sweep_from(args, experiment, jobs, out, config)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(experiment.report(results, out))
    print(f"wrote {out}/{FILENAME}, {wrote}", file=sys.stderr)
    return 1 if results.errors else 0


def run_script(parser: argparse.ArgumentParser,
               add_arguments: Callable[[argparse.ArgumentParser], None],
               main: Callable[[argparse.Namespace], int]) -> NoReturn:
    """An experiment module run as ``python -m``: ``parser`` given the module's options,
    ``main`` run on them; exits with its status."""
    add_arguments(parser)
    raise SystemExit(main(parser.parse_args()))


__all__ = ["BackendError", "Episode", "Experiment", "Job", "Results", "ResultsError",
           "ResultsWriteError", "SweepError", "add_arguments", "backend_from",
           "check_output_dir", "check_resumable", "comparable", "draw", "environment_note",
           "error_row", "execute", "load", "main_from", "pinned", "redraw", "resolve_experiment",
           "results_path", "run_script", "run_sweep", "sweep_from"]
