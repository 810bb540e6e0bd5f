"""Results files are data, never code: a corpus of damaged files, each refused (exit 2,
FILE:LINE:COL, no traceback) or, for a torn last line, reported and dropped; and
``--resume`` repairs what can be repaired by running those jobs again."""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from bt_clutter.experiments import catalog, engine
from bt_clutter.experiments.backends import InlineBackend
from bt_clutter.experiments.engine import Experiment, Job, comparable, run_sweep
from bt_clutter.experiments.results import ResultsError, load
from bt_clutter.programs.cli import main as cli

CALLS: list[str] = []


def strict_episode(job: Job) -> dict[str, Any]:
    CALLS.append(job.id)
    return {"status": "success", "count": job.seed, "draw": 0.5 * job.seed}


def strict_report(results: engine.Results, out_dir: Path) -> str:
    """Reads its columns without defaults, as the shipped reports do."""
    total = sum(r["count"] for r in results.rows)
    mean = sum(r["draw"] for r in results.rows) / max(1, len(results.rows))
    return f"total {total}, mean draw {mean:.2f}, {len(results.missing)} missing"


STRICT = catalog.register(Experiment("strict", episode=strict_episode, report=strict_report))
JOBS = [Job(f"j{i}", seed=i + 1, labels={"i": i}) for i in range(3)]


def sweep(out: Path, **kwargs: Any) -> engine.Results:
    return run_sweep(STRICT, JOBS, out, config={"n": 3}, backend=InlineBackend(),
                     progress=False, **kwargs)


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reference")
    sweep(out)
    return out / "results.jsonl"


PRINTED: list[str] = []  # what the last report printed on stdout


def report(where: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = cli(["experiment", "report", str(where)])
    captured = capsys.readouterr()
    PRINTED[:] = [captured.out]
    return code, captured.err


# --------------------------------------------------------------------------- the corpus
# Each case damages the reference file (header on line 1, rows of j0, j1, j2 on 2-4).
# refused: (line, col) where `report` must point; col None: any column.
# repairable: --resume drops the damage with a warning and runs the job again.

Lines = list[bytes]


def row_of(lines: Lines, n: int) -> dict[str, Any]:
    return json.loads(lines[n - 1])


def put(n: int, make: Callable[[dict[str, Any]], Any]) -> Callable[[Lines], Lines]:
    def mutate(lines: Lines) -> Lines:
        value = make(row_of(lines, n))
        lines[n - 1] = value if isinstance(value, bytes) else json.dumps(value).encode()
        return lines

    return mutate


def header(change: Callable[[dict[str, Any]], Any]) -> Callable[[Lines], Lines]:
    return put(1, change)


def without(row: dict[str, Any], key: str) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k != key}


ROWS = {  # name: (mutation, refused at (line, col), repairable by --resume)
    "job is a list": (put(3, lambda r: {**r, "job": ["j1"]}), (3, 2), True),
    "only a job": (put(3, lambda r: {"job": r["job"]}), (3, 1), True),
    "row is a list": (put(3, lambda r: [1, 2]), (3, 1), True),
    "row is a number": (put(3, lambda r: 7), (3, 1), True),
    "unknown job": (put(3, lambda r: {**r, "job": "zz"}), (3, 2), True),
    "status is a number": (put(3, lambda r: {**r, "status": 1}), (3, None), True),
    "error is null": (put(3, lambda r: {**r, "error": None}), (3, None), True),
    "wall time is text": (put(3, lambda r: {**r, "wall_time_s": "1s"}), (3, None), True),
    "no wall time": (put(3, lambda r: without(r, "wall_time_s")), (3, 1), True),
    "env is a number": (put(3, lambda r: {**r, "env": 3}), (3, None), True),
    "garbage in the middle": (put(3, lambda r: b"this is not json"), (3, 1), False),
    "torn in the middle": (put(3, lambda r: json.dumps(r).encode()[:20]), (3, None), False),
    "not UTF-8 in the middle": (put(3, lambda r: b'{"job": "\xff\xfe"}'), (3, 10), False),
}
LAST_LINES = {  # name: mutation; the last line is reported, dropped, and its job rerun
    "torn last row": put(4, lambda r: json.dumps(r).encode()[:25]),
    "garbage last line": lambda lines: [*lines, b"@@@ garbage"],
    "binary last line": lambda lines: [*lines, bytes(random.Random(4).randrange(256) for _ in range(40))],
    "not UTF-8 last row": put(4, lambda r: json.dumps(r).encode()[:10] + b"\xc3"),
}
HEADERS = {  # name: (mutation of line 1, column where it is refused, or None)
    "header is a list": (header(lambda h: [h]), 1),
    "header is torn": (header(lambda h: json.dumps(h).encode()[:30]), None),
    "header has no config": (header(lambda h: without(h, "config")), 1),
    "jobs are numbers": (header(lambda h: {**h, "jobs": [1, 2, 3]}), None),
    "config is a list": (header(lambda h: {**h, "config": []}), None),
    "version 2": (header(lambda h: {**h, "version": 2}), None),
    "not our format": (header(lambda h: {**h, "format": "other"}), 1),
    "report names os.system": (header(lambda h: {**h, "report": "os:system"}), None),
    "report names a stranger": (header(lambda h: {**h, "report": "subprocess:call"}), None),
    "unknown experiment": (header(lambda h: {**h, "experiment": "evil", "report": "os:system"}),
                           None),
}


def damaged(reference: Path, tmp_path: Path, mutate: Callable[[Lines], Lines]) -> Path:
    lines = reference.read_bytes().rstrip(b"\n").split(b"\n")
    out = tmp_path / "damaged"
    out.mkdir(parents=True)
    (out / "results.jsonl").write_bytes(b"\n".join(mutate(lines)) + b"\n")
    return out


def refused(code: int, err: str, path: Path, line: int, col: int | None) -> None:
    assert code == 2, err
    where = f"{path}:{line}:" + ("" if col is None else f"{col}:")
    assert where in err, err
    assert "Traceback" not in err


@pytest.mark.parametrize("name", sorted(ROWS))
def test_a_malformed_row_is_refused_by_report_and_repaired_by_resume(
        name: str, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mutate, (line, col), repairable = ROWS[name]
    out = damaged(reference, tmp_path, mutate)
    code, err = report(out, capsys)
    refused(code, err, out / "results.jsonl", line, col)
    CALLS.clear()
    if not repairable:  # not a row at all: nothing tells which job it was
        with pytest.raises(ResultsError, match=rf"results.jsonl:{line}:"):
            sweep(out, resume=True)
        return
    resumed = sweep(out, resume=True)
    assert CALLS == ["j1"], name
    assert f"results.jsonl:{line}:" in capsys.readouterr().err  # the warning names the line
    again = load(out)  # strict: the file is whole again
    assert not again.warnings
    assert comparable(again.rows, ("wall_time_s",)) == comparable(load(reference).rows,
                                                                  ("wall_time_s",))
    assert resumed.rows == again.rows


@pytest.mark.parametrize("name", sorted(LAST_LINES))
def test_a_torn_or_garbage_last_line_is_reported_then_dropped(
        name: str, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = damaged(reference, tmp_path, LAST_LINES[name])
    last = len((out / "results.jsonl").read_bytes().rstrip(b"\n").split(b"\n"))
    code, err = report(out, capsys)
    assert code == 0 and f"results.jsonl:{last}:" in err and "warning" in err, err
    CALLS.clear()
    sweep(out, resume=True)
    rerun = ["j2"] if last == 4 else []  # the torn row's job; appended garbage is no job
    assert rerun == CALLS
    assert not load(out).warnings and len(load(out).rows) == 3


@pytest.mark.parametrize("name", sorted(HEADERS))
def test_a_bad_header_is_refused_and_names_no_code_to_run(
        name: str, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    ran: list[Any] = []
    monkeypatch.setattr(os, "system", lambda *a: ran.append(a) or 0)
    monkeypatch.setattr(subprocess, "call", lambda *a, **k: ran.append(a) or 0)
    mutate, col = HEADERS[name]
    out = damaged(reference, tmp_path, mutate)
    code, err = report(out, capsys)
    refused(code, err, out / "results.jsonl", 1, col)
    assert not ran


def test_an_old_header_naming_a_registered_report_stays_readable(
        reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # an old file: no environments, its experiment under an old name, its report by path
    out = damaged(reference, tmp_path, header(lambda h: {
        **without(h, "environments"), "experiment": "strict-v0",
        "report": f"{strict_report.__module__}:strict_report"}))
    code, err = report(out, capsys)
    assert code == 0, err
    assert "total 6, mean draw 1.00, 0 missing" in PRINTED[0]
    no_report = damaged(reference, tmp_path / "b", header(lambda h: without(h, "report")))
    assert report(no_report, capsys)[0] == 0


WHOLE = {  # name: how to make DIR/results.jsonl (or what to pass), line and column
    "binary file": lambda p: p.write_bytes(bytes(random.Random(1).randrange(256)
                                                 for _ in range(4096))),
    "PNG file": lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(100)),
    "empty file": lambda p: p.write_bytes(b""),
    "blank lines": lambda p: p.write_bytes(b"\n\n  \n"),
    "plain text": lambda p: p.write_text("Just some notes.\nNot results.\n"),
    "YAML": lambda p: p.write_text("format: bt-clutter-results\nversion: 1\n"),
    "directory named results.jsonl": lambda p: p.mkdir(),
    "a pipe": lambda p: os.mkfifo(p),
    "missing": lambda p: None,
}


@pytest.mark.parametrize("name", sorted(WHOLE))
def test_a_file_that_is_not_a_results_file_is_refused(
        name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "results.jsonl"
    WHOLE[name](path)
    for where in (tmp_path, path):  # the directory, or the file itself
        code, err = report(where, capsys)
        refused(code, err, path, 1, None)


def test_report_on_a_plain_file_names_that_file(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text("hello\n")
    code, err = report(notes, capsys)
    refused(code, err, notes, 1, 1)


def test_rows_a_report_cannot_use_are_refused_at_their_row(
        reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = damaged(reference, tmp_path / "a", put(3, lambda r: without(r, "count")))
    code, err = report(missing, capsys)
    refused(code, err, missing / "results.jsonl", 3, 1)
    assert "no column 'count'" in err
    text = damaged(reference, tmp_path / "b", put(4, lambda r: {**r, "count": "three"}))
    code, err = report(text, capsys)
    refused(code, err, text / "results.jsonl", 4, None)
    assert "column 'count' is a string here, a number in 2 other rows" in err


def test_resume_refuses_garbage_but_not_an_unknown_column(reference: Path,
                                                          tmp_path: Path) -> None:
    extra = damaged(reference, tmp_path, put(2, lambda r: {**r, "note": "added by hand"}))
    CALLS.clear()
    sweep(extra, resume=True)
    assert CALLS == [] and load(extra).rows[0]["note"] == "added by hand"


def _other_user() -> list[str] | None:
    """A command prefix running as an unprivileged user (root reads any file)."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    return [setpriv, "--reuid=65534", "--regid=65534", "--clear-groups"] if setpriv else None


@pytest.mark.slow
@pytest.mark.skipif(_other_user() is None, reason="needs setpriv to drop root")
def test_an_unreadable_file_and_a_read_only_output_directory(reference: Path) -> None:
    prefix = _other_user()
    assert prefix is not None
    tmp_path = Path(tempfile.mkdtemp(prefix="bt-clutter-perm-"))  # reachable by that user
    tmp_path.chmod(0o755)
    try:
        _unreadable_and_read_only(prefix, tmp_path, reference)
    finally:
        shutil.rmtree(tmp_path, ignore_errors=True)


def _unreadable_and_read_only(prefix: list[str], tmp_path: Path, reference: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    shutil.copy(reference, locked / "results.jsonl")
    (locked / "results.jsonl").chmod(0o000)
    if prefix:
        os.chown(locked, 0, 0)
    base = [*prefix, sys.executable, "-m", "bt_clutter", "experiment"]
    read = subprocess.run([*base, "report", str(locked)], capture_output=True, text=True,
                          timeout=120)
    assert read.returncode == 2, read.stderr
    assert f"{locked / 'results.jsonl'}:1:1: cannot read it (Permission denied)" in read.stderr
    readonly = tmp_path / "readonly"
    readonly.mkdir(mode=0o555)
    readonly.chmod(0o555)
    run = subprocess.run([*base, "exploration", "--figure", "3.4", "--placements", "1", "--out", str(readonly / "x"),
                          "--no-progress"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    assert "cannot write there (Permission denied)" in run.stderr
    assert "Traceback" not in run.stderr + read.stderr
    assert not (readonly / "x").exists()
