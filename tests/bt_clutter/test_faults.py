"""Faults end cleanly: a full disk at any point of a run or a sweep, and a killed sweep.

The full-disk tests mount a small tmpfs (root only; ``-m "not mount"`` skips them,
and they skip themselves where mounting is not permitted). CI runs them: it runs
as root on the same kind of machine.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from bt_clutter import watchdog
from bt_clutter.experiments import catalog
from bt_clutter.experiments.backends import InlineBackend
from bt_clutter.experiments.engine import Experiment, Job, run_sweep
from bt_clutter.experiments.results import ResultsWriteError, load
from bt_clutter.recording import FOOTER
from bt_clutter.runner import run_tree

REPO = Path(__file__).resolve().parents[2]


def _mount(directory: Path, size: str) -> bool:
    if os.geteuid() != 0:
        return False
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs",
                           str(directory)], capture_output=True)
    return done.returncode == 0


@pytest.fixture
def small_disk(request: pytest.FixtureRequest) -> Iterator[Path]:
    """A tmpfs of ``size`` (the test's ``small_disk_size`` mark, default 400k)."""
    mark = request.node.get_closest_marker("small_disk_size")
    size = mark.args[0] if mark else "400k"
    directory = Path(tempfile.mkdtemp(prefix="bt-clutter-full-"))
    if not _mount(directory, size):
        directory.rmdir()
        pytest.skip("mounting a tmpfs needs root (and permission to mount)")
    try:
        yield directory
    finally:
        subprocess.run(["umount", "-l", str(directory)], check=False)
        directory.rmdir()


def fill(directory: Path, leave: int | None = None, size: int | None = None) -> None:
    """Write a filler file: ``size`` bytes, or all but ``leave`` bytes of free space."""
    filler = directory / "filler"
    filler.unlink(missing_ok=True)
    if size is None:
        assert leave is not None
        size = max(0, os.statvfs(directory).f_bavail * os.statvfs(directory).f_frsize - leave)
    with open(filler, "wb") as fh:
        fh.write(b"\0" * size)


# ---------------------------------------------------------------------- run --record --json

DRIVER = textwrap.dedent('''
    """Run `bt-clutter run explore --record --json` on a small disk, filled a bit more
    each time; one JSON line per run. exit_now is stubbed so that one process can make
    every run (it would end the process after the first failed recording)."""
    import contextlib, io, json, os, sys, time
    from pathlib import Path
    import bt_clutter.programs.cli as cli

    cli.exit_now = lambda code: None
    disk, runs, step = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
    for k in range(runs):
        for f in disk.iterdir():
            f.unlink()
        with open(disk / "filler", "wb") as fh:
            fh.write(b"\\0" * (k * step))
        err = io.StringIO()
        start = time.monotonic()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = cli.main(["run", "explore", "--seed", str(k), "--quiet",
                             "--record", str(disk / "run.rrd"), "--json", str(disk / "run.json")])
        seconds = time.monotonic() - start
        rrd = disk / "run.rrd"
        summary = disk / "run.json"
        print(json.dumps({"k": k, "code": code, "seconds": seconds, "stderr": err.getvalue(),
                          "rrd": rrd.read_bytes()[-16:].hex() if rrd.exists() else None,
                          "json": summary.read_text() if summary.exists() else None}), flush=True)
    os._exit(0)  # failed recordings are still open: do not wait for them at exit
''')


@pytest.mark.slow
@pytest.mark.mount
def test_a_disk_filling_up_during_run_record_json_never_hangs_20_times(small_disk: Path,
                                                                        tmp_path: Path) -> None:
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, str(driver), str(small_disk), "20", "20000"],
                          capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    runs = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(runs) == 20
    failed_outputs = set()
    for run in runs:
        assert run["seconds"] < 30, run
        assert "Traceback" not in run["stderr"], run["stderr"]
        if run["code"] == 0:  # everything fitted: a whole recording and summary
            assert bytes.fromhex(run["rrd"]).find(FOOTER) >= 0
            assert json.loads(run["json"])["status"] == "success"
            continue
        assert run["code"] == 3, run
        errors = [line for line in run["stderr"].splitlines() if line.startswith("error:")]
        assert len(errors) == 1, run["stderr"]  # one clear message
        assert "no space left on device" in errors[0].lower(), errors[0]
        failed_outputs |= {o for o in ("--record", "--json") if o in errors[0]}
        if run["json"] is not None:  # never a partial summary: whole, or absent
            assert json.loads(run["json"])["status"] == "error"
        assert run["rrd"] is not None  # what was written is kept
    codes = [r["code"] for r in runs]
    assert codes.count(3) >= 10 and codes[0] == 0, codes
    assert failed_outputs == {"--record", "--json"}  # the disk filled at both


@pytest.mark.slow
@pytest.mark.mount
@pytest.mark.small_disk_size("200k")
def test_the_command_itself_ends_with_status_3_on_a_full_disk(small_disk: Path) -> None:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    for extra in (["--record", str(small_disk / "a.rrd"), "--json", str(small_disk / "a.json")],
                  ["--json", str(small_disk / "b.json")]):
        if "--record" not in extra:
            fill(small_disk, leave=0)
        start = time.monotonic()
        done = subprocess.run([sys.executable, "-m", "bt_clutter", "run", "explore", "--quiet",
                               *extra], capture_output=True, text=True, timeout=120, env=env)
        assert time.monotonic() - start < 60
        assert done.returncode == 3, done.stderr
        assert done.stderr.count("error:") == 1 and "no space left" in done.stderr.lower()
        assert "Traceback" not in done.stderr
        assert not (small_disk / "b.json").exists()


class _DeadStream:
    """A rerun stream whose file writer has died (what a full disk leaves)."""

    def __getattr__(self, name: str) -> Any:
        def call(*args: Any, **kwargs: Any) -> None:
            if name not in ("set_time",):
                raise RuntimeError("File-writer thread shut down prematurely")

        return call


def test_a_recording_that_fails_mid_run_ends_it_with_status_error(
        write_tree: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(watchdog, "_ABANDONED", [])
    tree = write_tree("""
        tree: t
        world: clock
        primitives: {work: testing.scripted}
        root:
          repeat: {successes: 50, child: {primitive: {slot: work, steps: 3}}}
    """)

    def kill_at_tick_5(tick: int, loaded: Any) -> None:
        if tick == 5:
            loaded.ctx.run.recorder.stream = _DeadStream()

    summary = run_tree(tree, record=tmp_path / "r.rrd", json_path=tmp_path / "r.json",
                       on_tick=kill_at_tick_5)
    assert summary["status"] == "error" and summary["ticks"] == 6
    assert summary["reason"].startswith(f"--record {tmp_path / 'r.rrd'}: cannot write")
    assert json.loads((tmp_path / "r.json").read_text())["status"] == "error"
    assert watchdog.abandoned()  # the CLI ends such a process with os._exit
    # through the CLI: exit status 3 and one message (exit_now stubbed: this is pytest)
    import bt_clutter.programs.cli as cli

    monkeypatch.setattr(cli, "exit_now", lambda code: None)
    monkeypatch.setattr("bt_clutter.recording.Recorder.complete", lambda self: False)
    code = cli.main(["run", str(tree), "--quiet", "--record", str(tmp_path / "s.rrd")])
    err = capsys.readouterr().err
    assert code == 3 and err.count("error:") == 1 and "--record" in err


def test_a_flush_that_blocks_is_abandoned_within_its_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(watchdog, "_ABANDONED", [])
    start = time.monotonic()
    with pytest.raises(watchdog.WriterTimeout, match="flushing x did not finish within 0.2 s"):
        watchdog.bounded(lambda: time.sleep(30), 0.2, "flushing x")
    assert time.monotonic() - start < 2 and watchdog.abandoned() == ["flushing x"]


# ---------------------------------------------------------------------- results on a full disk

ROWS: list[str] = []


def wordy_episode(job: Job) -> dict[str, Any]:
    ROWS.append(job.id)
    return {"status": "ok", "text": "x" * 400}


def no_report(results: Any, out_dir: Path) -> str:
    return ""


WORDY = catalog.register(Experiment("wordy", episode=wordy_episode, report=no_report))


@pytest.mark.slow
@pytest.mark.mount
@pytest.mark.small_disk_size("64k")
def test_a_full_disk_stops_a_sweep_keeping_whole_rows_and_resume_finishes_it(
        small_disk: Path) -> None:
    jobs = [Job(f"j{i}", seed=i) for i in range(12)]
    out = small_disk / "sweep"
    fill(small_disk, leave=4096 + 2500)  # room for the header and a few rows
    with pytest.raises(ResultsWriteError, match="No space left on device"):
        run_sweep(WORDY, jobs, out, config={}, backend=InlineBackend(), progress=False)
    kept = load(out)  # strict: no torn row
    assert 0 < len(kept.rows) < 12 and not kept.warnings
    (small_disk / "filler").unlink()
    ROWS.clear()
    done = run_sweep(WORDY, jobs, out, config={}, backend=InlineBackend(), progress=False,
                     resume=True)
    assert len(done.rows) == 12 and [j.id for j in jobs[len(kept.rows):]] == ROWS


@pytest.mark.slow
@pytest.mark.mount
@pytest.mark.small_disk_size("128k")
def test_an_experiment_command_on_a_full_disk_exits_3(small_disk: Path) -> None:
    out = small_disk / "exp"
    fill(small_disk, leave=6000)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-m", "bt_clutter", "experiment", "exploration",
                           "--figure", "3.4", "--placements", "1", "--no-progress", "--out",
                           str(out)], capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 3, done.stderr[-2000:]
    assert "No space left on device" in done.stderr and "Traceback" not in done.stderr
    assert "continue with the same command and --resume" in done.stderr
    load(out)  # whatever it holds is whole


# ---------------------------------------------------------------------- SIGKILL of a sweep

SLEEPY = textwrap.dedent('''
    import sys, time
    from bt_clutter.experiments.backends import LocalBackend
    from bt_clutter.experiments.engine import Experiment, Job, run_sweep

    def episode(job):
        time.sleep(120)
        return {"status": "ok"}

    def report(results, out):
        return ""

    EXPERIMENT = Experiment("sleepy", episode=episode, report=report)

    if __name__ == "__main__":
        run_sweep(EXPERIMENT, [Job(f"j{i}", seed=i) for i in range(4)], sys.argv[1],
                  config={}, backend=LocalBackend(2), progress=False)
''')


def _descendants(pid: int) -> set[int]:
    found: set[int] = set()
    todo = [pid]
    while todo:
        parent = todo.pop()
        for task in Path(f"/proc/{parent}/task").glob("*"):
            try:
                children = (task / "children").read_text().split()
            except OSError:
                continue
            for child in map(int, children):
                if child not in found:
                    found.add(child)
                    todo.append(child)
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc")
def test_sigkill_of_a_two_worker_sweep_leaves_no_process_behind(tmp_path: Path) -> None:
    script = tmp_path / "sleepy.py"
    script.write_text(SLEEPY)
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    driver = subprocess.Popen([sys.executable, str(script), str(tmp_path / "out")], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        workers: set[int] = set()
        while time.monotonic() < deadline:  # the resource tracker and 2 workers
            workers = _descendants(driver.pid)
            if len(workers) >= 3 and all(Path(f"/proc/{p}").exists() for p in workers):
                break
            time.sleep(0.2)
        assert len(workers) >= 3, workers
        time.sleep(2.0)  # the workers are in their episodes
        driver.send_signal(signal.SIGKILL)
        driver.wait(timeout=10)
        time.sleep(5.0)
        left = {p for p in workers if _alive(p)}
        assert not left, f"still running 5 s after SIGKILL of the driver: {sorted(left)}"
    finally:
        for pid in _descendants(driver.pid) | workers:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)
        if driver.poll() is None:
            driver.kill()
