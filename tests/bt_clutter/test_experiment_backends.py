"""Real sweeps on every backend: equal rows whatever runs them, and a SIGKILL survived.

A small sorting sweep (4 bricks, 2 densities, 2 trials, both trees: 8 pybullet
episodes) and an exploration sweep run with one local worker, two local
workers and on a real local Ray with 2 CPUs started by the test; their rows
must be equal, wall-clock columns aside. Then a sweep subprocess is killed
with SIGKILL midway, resumed, and must end with the uninterrupted run's rows.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from bt_clutter.experiments import exploration, sorting
from bt_clutter.experiments.backends import Backend, LocalBackend, RayBackend
from bt_clutter.experiments.engine import comparable
from bt_clutter.experiments.results import load

SWEEP = {"trees": {"naive": "naive_sort", "efficient": "sort"}, "densities": (276.5, 526.3),
         "n_bricks": 4, "trials": 2, "seed": 0}
CLI_SWEEP = ["--bricks", "4", "--densities", "276.5", "526.3", "--trials", "2", "--seed", "0",
             "--approaches", "naive", "efficient"]


def sort_rows(out: Path, backend: Backend) -> list[dict[str, Any]]:
    sorting.run_experiment(**SWEEP, out_dir=out, backend=backend, progress=False, figures=False)
    return comparable(load(out).rows, sorting.EXPERIMENT.wall_clock)


def explore_rows(out: Path, backend: Backend) -> list[dict[str, Any]]:
    tasks = exploration.unique_tasks(["3.4", "3.5"], seed=3, placements=1)
    rows = exploration.run_tasks(tasks, out, backend=backend, progress=False)
    return comparable(rows, exploration.EXPERIMENT.wall_clock)


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[dict[str, Any]]]:
    """The reference: every sweep on one local worker process."""
    out = tmp_path_factory.mktemp("one_worker")
    return {"sorting": sort_rows(out / "sorting", LocalBackend(1)),
            "exploration": explore_rows(out / "exploration", LocalBackend(1))}


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    if os.environ.get("CI"):
        import ray  # CI installs the ray extra (scripts/setup.sh): never skip there
    else:
        ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.mark.slow
def test_reference_sweeps_are_real(one_worker: dict[str, list[dict[str, Any]]]) -> None:
    rows = one_worker["sorting"]
    assert len(rows) == 8 and "error" not in {r["status"] for r in rows}
    assert all(r["error"] == "" and r["objects"] == 4 and r["ticks"] > 100 for r in rows)
    assert sum(r["sorted_correctly"] for r in rows) >= 24  # the trees really sort
    assert {r["approach"] for r in rows} == {"naive", "efficient"}
    explore = one_worker["exploration"]  # 3.4 and 3.5 share 3x4-k5-adaptive-h2-p0
    assert len(explore) == 4 + 16 - 1 and sum(r["explored"] for r in explore) >= 15


@pytest.mark.slow
def test_two_local_workers_give_the_same_rows(
        tmp_path: Path, one_worker: dict[str, list[dict[str, Any]]]) -> None:
    assert sort_rows(tmp_path / "sorting", LocalBackend(2)) == one_worker["sorting"]
    assert explore_rows(tmp_path / "exploration", LocalBackend(2)) == one_worker["exploration"]


@pytest.mark.slow
def test_ray_gives_the_same_rows(tmp_path: Path, local_ray: None,
                                 one_worker: dict[str, list[dict[str, Any]]]) -> None:
    backend = RayBackend()  # joins the Ray this test started
    assert sort_rows(tmp_path / "sorting", backend) == one_worker["sorting"]
    assert explore_rows(tmp_path / "exploration", backend) == one_worker["exploration"]


def _rows_in(path: Path) -> int:
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


@pytest.mark.slow
def test_a_sweep_killed_midway_resumes_to_the_uninterrupted_rows(
        tmp_path: Path, one_worker: dict[str, list[dict[str, Any]]]) -> None:
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "bt_clutter", "experiment", "sorting", *CLI_SWEEP,
               "--workers", "2", "--out", str(out)]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    log = tmp_path / "first.log"
    with log.open("w") as stderr:
        sweep = subprocess.Popen(command, env=env, start_new_session=True,
                                 stdout=subprocess.DEVNULL, stderr=stderr)
    deadline = time.monotonic() + 240
    while _rows_in(out / "results.jsonl") < 2 and time.monotonic() < deadline:
        assert sweep.poll() is None, log.read_text()
        time.sleep(0.1)
    os.killpg(sweep.pid, signal.SIGKILL)  # the driver and its workers, mid-episode
    sweep.wait()
    survived = load(out).rows
    assert 2 <= len(survived) < 8, "the sweep was not stopped midway"
    resumed = subprocess.run([*command, "--resume"], env=env, capture_output=True, text=True,
                             timeout=400)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(survived)}/8 done" in resumed.stderr  # it started from the surviving rows
    final = load(out).rows
    by_job = {r["job"]: r for r in final}
    for row in survived:  # kept as written (their wall clock would differ if rerun)
        assert by_job[row["job"]] == row
    assert comparable(final, sorting.EXPERIMENT.wall_clock) == one_worker["sorting"]
    assert (out / "summary.md").exists() and (out / "runs.csv").exists()
