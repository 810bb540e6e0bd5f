"""The results file of a sweep: JSON Lines, one row appended and flushed per finished job.

A sweep writes ``results.jsonl`` into its output directory. The first line is
a header naming the experiment, the options that define the jobs (``config``),
the job ids in job order and the environments the rows came from; every
further line is one finished job's row::

    {"format": "bt-clutter-results", "version": 1, "experiment": "sorting",
     "report": "bt_clutter.experiments.sorting:report", "config": {...},
     "jobs": ["d276.5-t0-naive", ...], "environments": {"2d52714e2aa8": {...}}}
    {"job": "d276.5-t0-naive", "density": 276.5, ..., "status": "success", "error": "",
     "wall_time_s": 21.3, "env": "2d52714e2aa8"}

A results file is data, never code: ``experiment report`` finds the report by
the experiment's registered name (:mod:`~bt_clutter.experiments.catalog`); the
header's ``report`` field is only checked against it.

Reading is strict (:func:`load`): every problem is a :class:`ResultsError`
naming ``FILE:LINE:COL`` -- a missing, unreadable or non-UTF-8 file, a
directory, a bad header, a row that is not an object with a string ``job``
listed in the header, a string ``status`` and ``error`` and a numeric
``wall_time_s``. One exception: a torn or garbage *last* line (what a crash
mid-write leaves) is reported in ``Results.warnings`` and dropped.
``load(..., repair=True)`` (what ``--resume`` uses) also drops malformed rows
that are valid JSON, with a warning each, so their jobs run again.

Rows are appended in completion order, so a crash loses only the jobs in
flight. When a job has several rows (an error row, then a successful retry
after ``--resume``) the last one counts. :meth:`ResultsFile.compact` rewrites
the file in job order, which the engine does when a sweep ends, so the finished
file does not depend on the backend or the number of workers. A write that
fails (a full disk) leaves the file as it was before that row
(:class:`ResultsWriteError`).

Values are strict JSON: tuples become lists, numpy scalars plain numbers,
NaN and infinities ``null``. Details: ``docs/experiments.md``.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> f = ResultsFile.create(d / "results.jsonl", Header("demo", "m:report", {}, ["a", "b"]))
    >>> f.append({"job": "b", "x": float("nan"), "status": "ok", "error": "", "wall_time_s": 1})
    >>> f.append({"job": "a", "x": (1, 2), "status": "ok", "error": "", "wall_time_s": 1}); f.close()
    >>> [r["job"] for r in load(d).rows], load(d).rows[1]["x"]
    (['a', 'b'], None)
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import math
import os
import stat
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bt_clutter.watchdog import WriterTimeout, bounded

FORMAT = "bt-clutter-results"
VERSION = 1
FILENAME = "results.jsonl"
MAX_BYTES = 1 << 30  # a results file larger than this is not one of ours
WRITE_SECONDS = 30.0  # bound on one row's write (a hung network file system)


class ResultsError(ValueError):
    """A results file that cannot be read, resumed or written (the message says why)."""


class ResultsWriteError(OSError):
    """A row or a rewrite that could not be written (full disk, I/O error, a hung
    file system): the file holds every row before it."""


def plain(value: Any) -> Any:
    """``value`` as strict-JSON data: lists for tuples and arrays, floats for numpy
    scalars, ``None`` for NaN and infinities (JSON has neither)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    tolist = getattr(value, "tolist", None)  # numpy scalars and arrays
    if callable(tolist):
        return plain(tolist())
    if hasattr(value, "value") and isinstance(value.value, str):  # enums
        return value.value
    return str(value)


def dumps(record: Mapping[str, Any]) -> str:
    return json.dumps(plain(record), ensure_ascii=False, allow_nan=False)


@dataclass(frozen=True)
class Header:
    """The first line: what produced the rows, with which options, where."""

    experiment: str  # the registered name, e.g. "sorting": how `report` finds the report
    report: str  # "module:function" of that report; checked, never imported from the file
    config: Mapping[str, Any]  # the options that define the jobs (compared on --resume)
    jobs: Sequence[str]  # job ids in job order
    environments: Mapping[str, Any] = field(default_factory=dict)  # env id -> description
    # One record per invocation that wrote rows (the sweep, then each --resume): command,
    # commit, machine, dates (bt_clutter.experiments.provenance). Optional: older files
    # have none, and their readers ignore it.
    runs: Sequence[Mapping[str, Any]] = ()

    def record(self) -> dict[str, Any]:
        record = {"format": FORMAT, "version": VERSION, "experiment": self.experiment,
                  "report": self.report, "config": plain(self.config), "jobs": list(self.jobs),
                  "environments": plain(self.environments)}
        if self.runs:
            record["runs"] = plain(list(self.runs))
        return record


@dataclass
class Results:
    """A results file read back: its header and the last row of each job, in job order."""

    path: Path
    header: Header
    rows: list[dict[str, Any]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)  # lines dropped, as FILE:LINE:COL: ...
    lines: dict[str, int] = field(default_factory=dict)  # job -> line number of its row

    @property
    def config(self) -> Mapping[str, Any]:
        """The options that define the jobs (the header's)."""
        return self.header.config

    @property
    def experiment(self) -> str:
        """The experiment's name (the header's)."""
        return self.header.experiment

    @property
    def directory(self) -> Path:
        """The sweep's output directory, where the report writes."""
        return self.path.parent

    @property
    def missing(self) -> list[str]:
        """Jobs of the header with no row yet (a sweep that was stopped)."""
        done = {r["job"] for r in self.rows}
        return [j for j in self.header.jobs if j not in done]

    @property
    def errors(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r.get("status") == "error"]

    @property
    def finished(self) -> list[dict[str, Any]]:
        """The rows of jobs that ran to their end (not error rows): what reports use."""
        return [r for r in self.rows if r.get("status") != "error"]

    def shortfall(self, label: str) -> str:
        """``"N of M LABEL are missing or failed (see results.jsonl)"``, or ``""`` when
        every job finished (a report says so next to its tables)."""
        gap = len(self.header.jobs) - len(self.finished)
        return (f"{gap} of {len(self.header.jobs)} {label} are missing or failed (see "
                f"{FILENAME})") if gap else ""


def results_path(where: str | Path) -> Path:
    """The results file ``where`` names: a directory's ``results.jsonl``, or the file."""
    p = Path(where)
    try:
        is_dir = stat.S_ISDIR(p.stat().st_mode)
    except OSError:  # missing, or not reachable (the error comes when it is read)
        return p if p.suffix == ".jsonl" else p / FILENAME
    return p / FILENAME if is_dir and p.name != FILENAME else p


def _col(line: str, key: str) -> int:
    """1-based column of ``"key"`` in a JSON line (1 when absent)."""
    found = line.find(f'"{key}"')
    return found + 1 if found >= 0 else 1


def _read(path: Path) -> bytes:
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ResultsError(f"{path}:1:1: no results file (run the experiment with --out "
                           f"{path.parent} first)") from None
    except OSError as exc:
        raise ResultsError(f"{path}:1:1: cannot read it ({exc.strerror})") from None
    if stat.S_ISDIR(info.st_mode):
        raise ResultsError(f"{path}:1:1: is a directory, not a results file")
    if not stat.S_ISREG(info.st_mode):
        raise ResultsError(f"{path}:1:1: not a regular file (a device, pipe or socket)")
    if info.st_size > MAX_BYTES:
        raise ResultsError(f"{path}:1:1: {info.st_size} bytes, more than a results file's "
                           f"{MAX_BYTES} (is it one?)")
    try:
        with path.open("rb") as fh:
            return fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ResultsError(f"{path}:1:1: cannot read it ({exc.strerror})") from None


def _header(line: str, path: Path) -> Header:
    not_ours = (f"{path}:1:1: not a bt-clutter results file (expected a header line with "
                f'"format": "{FORMAT}")')
    try:
        record = json.loads(line)
    except json.JSONDecodeError as exc:
        if line.lstrip().startswith("{"):
            raise ResultsError(f"{path}:1:{exc.colno}: bad header line: {exc.msg}") from None
        raise ResultsError(not_ours) from None
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise ResultsError(not_ours)
    if record.get("version") != VERSION:
        raise ResultsError(f"{path}:1:{_col(line, 'version')}: results format version "
                           f"{record.get('version')!r}; this bt-clutter reads version {VERSION}")
    checks = (("experiment", str, "a string"), ("config", dict, "an object"),
              ("jobs", list, "a list of job ids"), ("report", str, "a string"),
              ("environments", dict, "an object"), ("runs", list, "a list of run records"))
    for key, kind, what in checks:
        if key not in record and key in ("report", "environments", "runs"):
            continue
        if key not in record:
            raise ResultsError(f"{path}:1:1: the header has no {key!r}")
        if not isinstance(record[key], kind):
            raise ResultsError(f"{path}:1:{_col(line, key)}: header field {key!r} must be {what}")
    jobs = record["jobs"]
    if not all(isinstance(j, str) for j in jobs):
        raise ResultsError(f"{path}:1:{_col(line, 'jobs')}: header field 'jobs' must be a "
                           "list of job ids (strings)")
    runs = [dict(r) for r in record.get("runs", []) if isinstance(r, dict)]
    return Header(record["experiment"], record.get("report", ""), record["config"], jobs,
                  record.get("environments", {}), runs)


def _number(value: Any) -> bool:
    return value is None or (isinstance(value, int | float) and not isinstance(value, bool))


def row_problem(row: Any, line: str, jobs: set[str]) -> tuple[int, str] | None:
    """What is wrong with a parsed row, as ``(column, message)``; None for a good row."""
    if not isinstance(row, dict):
        return 1, f"a row must be a JSON object, got {type(row).__name__}"
    if "job" not in row:
        return 1, 'a row must have a "job" key'
    job = row["job"]
    if not isinstance(job, str):
        return _col(line, "job"), f'"job" must be a job id (a string), got {json.dumps(job)[:40]}'
    if job not in jobs:
        return _col(line, "job"), f"job {job!r} is not one of the header's jobs"
    for key, ok, what in (("status", lambda v: isinstance(v, str), "a string"),
                          ("error", lambda v: isinstance(v, str), "a string"),
                          ("wall_time_s", _number, "a number")):
        if key not in row:
            return 1, f"incomplete row of job {job!r}: no {key!r}"
        if not ok(row[key]):
            return _col(line, key), f"row of job {job!r}: {key!r} must be {what}"
    if "env" in row and not isinstance(row["env"], str):
        return _col(line, "env"), f"row of job {job!r}: 'env' must be an environment id"
    return None


def load(where: str | Path, *, repair: bool = False) -> Results:
    """Read a results file (or the ``results.jsonl`` of a directory); see the module
    docstring for what is refused. ``repair=True`` (``--resume``) drops rows that
    parse but are malformed, with a warning each, instead of refusing the file."""
    path = results_path(where)
    data = _read(path)
    raw = data.split(b"\n")
    last = max((i for i, b in enumerate(raw) if b.strip()), default=-1)
    if last < 0:
        raise ResultsError(f"{path}:1:1: empty results file")
    try:
        first = raw[0].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ResultsError(f"{path}:1:{exc.start + 1}: not a bt-clutter results file "
                           "(not UTF-8 text)") from None
    header = _header(first, path)
    jobs = set(header.jobs)
    order = {j: i for i, j in enumerate(header.jobs)}
    latest: dict[str, dict[str, Any]] = {}
    lines: dict[str, int] = {}
    warnings: list[str] = []
    for index in range(1, last + 1):
        number = index + 1
        if not raw[index].strip():
            continue
        try:
            line = raw[index].decode("utf-8")
            row = json.loads(line)
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            col = exc.start + 1 if isinstance(exc, UnicodeDecodeError) else exc.colno
            msg = "not UTF-8 text" if isinstance(exc, UnicodeDecodeError) else exc.msg
            if index == last:  # torn by a crash mid-write, or garbage appended
                warnings.append(f"{path}:{number}:{col}: warning: the last line is not a "
                                f"complete row ({msg}); dropped (--resume runs its job again)")
                break
            raise ResultsError(f"{path}:{number}:{col}: corrupt row: {msg}") from None
        problem = row_problem(row, line, jobs)
        if problem is not None:
            col, message = problem
            if not repair:
                raise ResultsError(f"{path}:{number}:{col}: {message}")
            warnings.append(f"{path}:{number}:{col}: warning: {message}; dropped "
                            "(its job runs again)")
            continue
        latest[row["job"]] = row
        lines[row["job"]] = number
    rows = sorted(latest.values(), key=lambda r: order[r["job"]])
    return Results(path, header, rows, warnings, lines)


def _raise_write(path: Path, exc: BaseException) -> None:
    if isinstance(exc, WriterTimeout):
        raise ResultsWriteError(errno.ETIMEDOUT, f"{path}: {exc}") from None
    if isinstance(exc, OSError):
        raise ResultsWriteError(exc.errno or errno.EIO,
                                f"{path}: cannot write ({exc.strerror or exc})") from None
    raise exc


class ResultsFile:
    """The open results file of a running sweep; one writer at a time (``flock``).

    Rows go straight to the file descriptor (no buffer that a failing close would
    flush again); a row that cannot be written whole is cut off again, so the file
    always ends with a complete row."""

    def __init__(self, path: Path, fd: int) -> None:
        self.path = path
        self._fd = fd

    @staticmethod
    def _lock(path: Path, fd: int) -> None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ResultsError(f"{path}: another sweep is writing this file") from None

    @classmethod
    def _open(cls, path: Path) -> ResultsFile:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
        except OSError as exc:
            raise ResultsError(f"{path}: cannot write there ({exc.strerror})") from None
        cls._lock(path, fd)
        return cls(path, fd)

    @classmethod
    def create(cls, path: Path, header: Header) -> ResultsFile:
        """Start a new file (an existing one is replaced)."""
        f = cls._open(path)
        try:
            os.ftruncate(f._fd, 0)
            f._write(header.record())
        except BaseException:
            f.close()
            raise
        return f

    @classmethod
    def reopen(cls, results: Results) -> ResultsFile:
        """Continue ``results``' file: rewritten first with one valid row per job, so a
        line torn by a crash never runs into the next row."""
        f = cls._open(results.path)
        try:
            f.compact(results.header, results.rows)
        except BaseException:
            f.close()
            raise
        return f

    def _write(self, record: Mapping[str, Any]) -> None:
        data = (dumps(record) + "\n").encode("utf-8")
        fd = self._fd

        def write() -> None:
            size = os.fstat(fd).st_size
            try:
                view = memoryview(data)
                while view:
                    view = view[os.write(fd, view):]
            except OSError:
                os.ftruncate(fd, size)  # no torn row: the file ends as it did
                raise

        # os.write, not a buffered file: the row survives the process dying (SIGKILL
        # included); only a power cut can lose the last rows.
        try:
            bounded(write, WRITE_SECONDS, f"writing {self.path}")
        except (OSError, WriterTimeout) as exc:
            _raise_write(self.path, exc)

    def append(self, row: Mapping[str, Any]) -> None:
        self._write(row)

    def compact(self, header: Header, rows: Sequence[Mapping[str, Any]]) -> None:
        """Rewrite the file as ``header`` + ``rows`` (in the order given), atomically:
        when the rewrite fails the file is left as it was."""
        tmp = self.path.with_name(self.path.name + ".tmp")
        text = "".join(dumps(r) + "\n" for r in [header.record(), *rows]).encode("utf-8")

        def rewrite() -> int:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            try:
                view = memoryview(text)
                while view:
                    view = view[os.write(fd, view):]
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, self.path)
            # keep appending to (and holding the lock on) the new file
            new = os.open(self.path, os.O_RDWR | os.O_APPEND)
            fcntl.flock(new, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return new

        try:
            new = bounded(rewrite, WRITE_SECONDS, f"rewriting {self.path}")
        except (OSError, WriterTimeout) as exc:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
            _raise_write(self.path, exc)
        os.close(self._fd)
        self._fd = new

    def close(self) -> None:
        if self._fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
