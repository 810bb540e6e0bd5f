"""The results file of a sweep: JSON Lines, one row appended and flushed per finished job.

A sweep writes ``results.jsonl`` into its output directory. The first line is
a header naming the experiment, its report function, the options that define
the jobs (``config``) and the job ids in job order; every further line is one
finished job's row::

    {"format": "bt-clutter-results", "version": 1, "experiment": "sorting",
     "report": "bt_clutter.experiments.sorting:report", "config": {...}, "jobs": ["d276.5-t0-naive", ...]}
    {"job": "d276.5-t0-naive", "density": 276.5, ..., "status": "success", "error": "", "wall_time_s": 21.3}

Rows are appended in completion order, so a crash loses only the jobs in
flight; a truncated last line (the process died mid-write) is ignored. When
a job has several rows (an error row, then a successful retry after
``--resume``) the last one counts. :meth:`ResultsFile.compact` rewrites the
file in job order, which the engine does when a sweep ends, so the finished
file does not depend on the backend or the number of workers.

Values are strict JSON: tuples become lists, numpy scalars plain numbers,
NaN and infinities ``null``. Details: ``docs/experiments.md``.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> f = ResultsFile.create(d / "results.jsonl", Header("demo", "m:report", {}, ["a", "b"]))
    >>> f.append({"job": "b", "x": float("nan")}); f.append({"job": "a", "x": (1, 2)}); f.close()
    >>> [r["job"] for r in load(d).rows], load(d).rows[1]["x"]
    (['a', 'b'], None)
"""

from __future__ import annotations

import fcntl
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

FORMAT = "bt-clutter-results"
VERSION = 1
FILENAME = "results.jsonl"


class ResultsError(ValueError):
    """A results file that cannot be read, resumed or written (the message says why)."""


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
    """The first line: what produced the rows and how to report them."""

    experiment: str  # e.g. "sorting"
    report: str  # "module:function" called by `bt-clutter experiment report DIR`
    config: Mapping[str, Any]  # the options that define the jobs (compared on --resume)
    jobs: Sequence[str]  # job ids in job order
    # One record per invocation that wrote rows (the sweep, then each --resume): command,
    # commit, machine, dates (bt_clutter.experiments.provenance). Optional: older files
    # have none, and their readers ignore it.
    runs: Sequence[Mapping[str, Any]] = ()

    def record(self) -> dict[str, Any]:
        record = {"format": FORMAT, "version": VERSION, "experiment": self.experiment,
                  "report": self.report, "config": plain(self.config), "jobs": list(self.jobs)}
        if self.runs:
            record["runs"] = plain(list(self.runs))
        return record


@dataclass
class Results:
    """A results file read back: its header and the last row of each job, in job order."""

    path: Path
    header: Header
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def config(self) -> Mapping[str, Any]:
        return self.header.config

    @property
    def experiment(self) -> str:
        return self.header.experiment

    @property
    def directory(self) -> Path:
        return self.path.parent

    @property
    def missing(self) -> list[str]:
        """Jobs of the header with no row yet (a sweep that was stopped)."""
        done = {r["job"] for r in self.rows}
        return [j for j in self.header.jobs if j not in done]

    @property
    def errors(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r.get("status") == "error"]


def _path(where: str | Path) -> Path:
    p = Path(where)
    return p / FILENAME if p.is_dir() or p.suffix != ".jsonl" else p


def _header_from(record: Mapping[str, Any], path: Path) -> Header:
    if record.get("format") != FORMAT:
        raise ResultsError(f"{path}:1:1: not a bt-clutter results file (expected a header "
                           f'line with "format": "{FORMAT}")')
    if record.get("version") != VERSION:
        raise ResultsError(f"{path}:1:1: results format version {record.get('version')!r}; "
                           f"this bt-clutter reads version {VERSION}")
    try:
        runs = record.get("runs") or []
        return Header(str(record["experiment"]), str(record["report"]),
                      dict(record["config"]), [str(j) for j in record["jobs"]],
                      [dict(r) for r in runs if isinstance(r, Mapping)])
    except (KeyError, TypeError) as exc:
        raise ResultsError(f"{path}:1:1: header lacks {exc}") from None


def load(where: str | Path) -> Results:
    """Read a results file (or the ``results.jsonl`` of a directory).

    Raises :class:`ResultsError` naming ``file:line:col`` for a missing file, a
    bad header or a corrupt row; a truncated *last* line is skipped silently
    (it is what a crash mid-write leaves)."""
    path = _path(where)
    try:
        lines = path.read_text(encoding="utf-8").split("\n")
    except FileNotFoundError:
        raise ResultsError(f"{path}: no results file (run the experiment with --out "
                           f"{path.parent} first)") from None
    if not lines or not lines[0].strip():
        raise ResultsError(f"{path}:1:1: empty results file")
    try:
        header = _header_from(json.loads(lines[0]), path)
    except json.JSONDecodeError as exc:
        raise ResultsError(f"{path}:1:{exc.colno}: bad header line: {exc.msg}") from None
    order = {j: i for i, j in enumerate(header.jobs)}
    latest: dict[str, dict[str, Any]] = {}
    last = max(i for i, line in enumerate(lines) if line.strip())
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            if number - 1 == last:  # torn by a crash mid-write
                break
            raise ResultsError(f"{path}:{number}:{exc.colno}: corrupt row: {exc.msg}") from None
        if not isinstance(row, dict) or "job" not in row:
            raise ResultsError(f'{path}:{number}:1: a row must be an object with a "job" key')
        latest[str(row["job"])] = row
    rows = sorted(latest.values(), key=lambda r: order.get(r["job"], len(order)))
    return Results(path, header, rows)


class ResultsFile:
    """The open results file of a running sweep; one writer at a time (``flock``)."""

    def __init__(self, path: Path, handle: IO[str]) -> None:
        self.path = path
        self._handle = handle

    @classmethod
    def _open(cls, path: Path, mode: str) -> ResultsFile:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle = path.open(mode, encoding="utf-8")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            raise ResultsError(f"{path}: another sweep is writing this file") from None
        return cls(path, handle)

    @classmethod
    def create(cls, path: Path, header: Header) -> ResultsFile:
        """Start a new file (an existing one is replaced)."""
        f = cls._open(path, "a+")
        f._handle.seek(0)
        f._handle.truncate()
        f._write(header.record())
        return f

    @classmethod
    def reopen(cls, results: Results) -> ResultsFile:
        """Continue ``results``' file: rewritten first with one valid row per job, so a
        line torn by a crash never runs into the next row."""
        f = cls._open(results.path, "a+")
        f.compact(results.header, results.rows)
        return f

    def _write(self, record: Mapping[str, Any]) -> None:
        self._handle.write(dumps(record) + "\n")
        # flush, not fsync: the row survives the process dying (SIGKILL included);
        # only a power cut can lose the last rows.
        self._handle.flush()

    def append(self, row: Mapping[str, Any]) -> None:
        self._write(row)

    def compact(self, header: Header, rows: Sequence[Mapping[str, Any]]) -> None:
        """Rewrite the file as ``header`` + ``rows`` (in the order given), atomically."""
        tmp = self.path.with_name(self.path.name + ".tmp")
        with tmp.open("w", encoding="utf-8") as out:
            out.write(dumps(header.record()) + "\n")
            for row in rows:
                out.write(dumps(row) + "\n")
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, self.path)
        # keep appending to (and holding the lock on) the new file
        handle = self.path.open("a", encoding="utf-8")
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        self._handle.close()
        self._handle = handle

    def close(self) -> None:
        self._handle.close()

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
