"""Watching a run live: served to a web viewer, streamed to a running viewer, spawned.

The reader is rerun's own: the ``rerun`` command connects to the served run
(``rerun URL --save FILE``) or listens for one (``rerun --save FILE``) and
writes what it receives, which ``rerun.chunk.RrdReader`` reads back. Every
server binds 127.0.0.1 on ports the system hands out.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from bt_clutter.programs.cli import main
from bt_clutter.recording import Sinks
from bt_clutter.runner import run_tree

pytestmark = pytest.mark.filterwarnings("ignore:RRD file has no footer")
RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def entities(path: Path) -> set[str]:
    """What a file being written holds so far (a torn last message is retried later)."""
    try:
        return {str(c.entity_path) for c in RrdReader(str(path)).stream().to_chunks()}
    except Exception:
        return set()


def wait_for(check, seconds: float = 60.0) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if check():
            return True
        time.sleep(0.25)
    return False


@pytest.mark.slow
def test_a_served_run_is_read_back_while_it_goes_on(tmp_path):
    web, grpc = free_port(), free_port()
    release = threading.Event()
    ticks: list[int] = []
    summary: dict = {}

    def hold(tick, loaded):  # the run waits at tick 3 until the reader has seen it
        ticks.append(tick)
        if tick == 3:
            release.wait(90)

    def run():
        summary.update(run_tree("explore", seed=3, record=tmp_path / "file.rrd", on_tick=hold,
                                live=Sinks(serve_web=web, grpc_port=grpc)))

    runner = threading.Thread(target=run, daemon=True)
    runner.start()
    saved = tmp_path / "live.rrd"
    reader = None
    try:
        assert wait_for(lambda: 3 in ticks), "the run did not start"
        reader = subprocess.Popen(
            [RERUN, "--bind", "127.0.0.1", "--port", str(free_port()),
             f"rerun+http://127.0.0.1:{grpc}/proxy", "--save", str(saved)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        wanted = {"/bt/tree", "/bt/events", "/world/grid/image", "/world/belief"}
        assert wait_for(lambda: wanted <= entities(saved)), entities(saved)
        assert not summary and ticks[-1] == 3  # read while the run is still going
        with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=10) as page:
            assert page.status == 200  # the web viewer is served too
    finally:
        release.set()
        runner.join(60)
        if reader is not None:
            stop(reader)
    assert summary["status"] == "success"
    assert "/world/grid/image" in entities(tmp_path / "file.rrd")  # --record as well


@pytest.mark.slow
def stop(viewer: subprocess.Popen) -> None:
    """End a viewer started with ``start_new_session``: the ``rerun`` script runs the
    viewer binary as its child, so the whole group goes, or the binary outlives the test."""
    os.killpg(viewer.pid, signal.SIGTERM)
    try:
        viewer.wait(10)
    except subprocess.TimeoutExpired:
        os.killpg(viewer.pid, signal.SIGKILL)
        viewer.wait(10)


def test_connect_streams_to_a_running_viewer_and_records_too(tmp_path, capsys):
    port = free_port()
    saved = tmp_path / "received.rrd"
    viewer = subprocess.Popen([RERUN, "--bind", "127.0.0.1", "--port", str(port),
                               "--save", str(saved)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    try:
        time.sleep(1.0)
        code = main(["run", "explore", "--quiet", "--connect", f"127.0.0.1:{port}",
                     "--record", str(tmp_path / "run.rrd")])
        assert code == 0
        assert wait_for(lambda: "/world/belief" in entities(saved), 30)
    finally:
        stop(viewer)
    assert "/world/belief" in entities(tmp_path / "run.rrd")


def test_view_without_a_display_says_so(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "explore", "--quiet", "--view"]) == 2
    err = capsys.readouterr().err
    assert "--view" in err and "needs a display" in err and "--serve-web" in err


def test_the_serve_web_option_names_the_url_to_open(capsys):
    sinks = Sinks(serve_web=9090, grpc_port=9876)
    assert sinks.web_url() == ("http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F"
                               "127.0.0.1%3A9876%2Fproxy")
    assert Sinks(serve_web=9090, bind="0.0.0.0").grpc_url() == \
        "rerun+http://127.0.0.1:9876/proxy"


@pytest.mark.parametrize("address", ["9876", "10.1.2.3:9000", "rerun+http://h:1/proxy"])
def test_viewer_addresses(address):
    from bt_clutter.recording import connect_url

    url = connect_url(address)
    assert url.startswith("rerun+http://") and url.endswith("/proxy")
