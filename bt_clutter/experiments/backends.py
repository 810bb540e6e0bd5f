"""Backends run a sweep's jobs: in this process, in local worker processes, or on Ray.

A backend takes the engine's ``call(episode, job) -> row`` (which already turns
an exception into an error row) and yields ``(index, row)`` as jobs finish,
in completion order; the engine writes and orders them. None of them is a
scheduler of ours: the local backend is ``concurrent.futures``, the Ray one
Ray's task API.

* :class:`InlineBackend` -- one job after the other in this process (tests,
  debugging with ``pdb``);
* :class:`LocalBackend` -- ``--backend local --workers N``: N worker processes
  (``spawn``: fresh interpreters, as on a cluster, so no state leaks from the
  driver into episodes) that end when the driver dies, even by SIGKILL;
* :class:`RayBackend` -- ``--backend ray [--address ADDR]``: one Ray task per
  episode on an existing cluster (``auto``, ``host:port``, ``ray://...``) or on a
  local Ray started for the run with ``--workers`` CPUs. pybullet worlds
  connect in DIRECT mode on their own client inside each worker process.

Every backend sets one BLAS/OpenMP thread per episode (unless the caller set
them): N parallel episodes each spawning N BLAS threads would only fight over
the cores.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

Row = dict[str, Any]
Call = Callable[[Callable[[Any], Row], Any], Row]
ErrorRow = Callable[[Any, str], Row]

THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class BackendError(ValueError):
    """A backend that cannot run here (Ray missing, bad address, bad worker count)."""


def single_threaded_env() -> dict[str, str]:
    """Environment with one BLAS/OpenMP thread unless the caller already chose."""
    return {v: os.environ.get(v, "1") for v in THREAD_VARS}


class Backend(Protocol):
    name: str
    workers: int

    def run(self, call: Call, episode: Callable[[Any], Row], jobs: Sequence[Any],
            error_row: ErrorRow) -> Iterator[tuple[int, Row]]: ...


class InlineBackend:
    """Jobs one after the other in this process.

    An episode that runs a tree turns Ctrl-C into an ``interrupted`` summary;
    here that must stop the sweep instead, so SIGINT is noted and re-raised
    once the episode has returned."""

    name = "inline"
    workers = 1

    def run(self, call: Call, episode: Callable[[Any], Row], jobs: Sequence[Any],
            error_row: ErrorRow) -> Iterator[tuple[int, Row]]:
        for i, job in enumerate(jobs):
            interrupted: list[bool] = []

            def note(signum: int, frame: Any, interrupted: list[bool] = interrupted) -> None:
                interrupted.append(True)
                raise KeyboardInterrupt

            try:
                previous = signal.signal(signal.SIGINT, note)
            except ValueError:  # not the main thread: leave signals alone
                previous = None
            try:
                row = call(episode, job)
            finally:
                if previous is not None:
                    signal.signal(signal.SIGINT, previous)
            if interrupted:
                raise KeyboardInterrupt
            yield i, row


PARENT_POLL_SECONDS = 0.5  # how often a worker checks that its driver is alive


def _exit_with_parent(parent: int) -> None:
    """End this worker when the driver ``parent`` dies, even by SIGKILL (which runs
    no clean-up in the driver): the kernel sends SIGKILL on the parent's death
    (Linux ``prctl(PR_SET_PDEATHSIG)``), and a thread polling the parent pid
    covers the platforms without it. Otherwise the workers would stay blocked on
    their call queue forever, and Python's resource tracker with them."""
    with contextlib.suppress(Exception):  # not Linux, or no libc: the poll alone
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    if os.getppid() != parent:  # the driver died before prctl took effect
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="exit with the driver", daemon=True).start()


def _worker_init(env: Mapping[str, str], parent: int | None = None) -> None:
    # Only the driver handles Ctrl-C: it stops the sweep and ends the workers.
    # A worker that saw SIGINT would finish its tree as "interrupted" instead.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.update(env)
    if parent is not None:
        _exit_with_parent(parent)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End running episodes now (Ctrl-C, SIGTERM): their rows are lost anyway."""
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14+
    if callable(terminate):
        terminate()
    else:
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


class LocalBackend:
    """``workers`` local processes through :class:`concurrent.futures.ProcessPoolExecutor`.

    At most ``2 * workers`` jobs are submitted at a time: enough to keep every
    worker busy between two results, few enough that a worker dying (a segfault
    in a native library breaks the whole pool) costs only the jobs in flight,
    which are recorded as errors; the sweep goes on in a new pool."""

    name = "local"

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise BackendError(f"--workers must be at least 1, got {workers}")
        self.workers = workers

    def _pool(self) -> ProcessPoolExecutor:
        env = single_threaded_env()
        return ProcessPoolExecutor(max_workers=self.workers,
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_worker_init, initargs=(env, os.getpid()))

    def run(self, call: Call, episode: Callable[[Any], Row], jobs: Sequence[Any],
            error_row: ErrorRow) -> Iterator[tuple[int, Row]]:
        queue = iter(enumerate(jobs))
        running: dict[Future[Row], int] = {}
        pool = self._pool()
        finished = False
        idle_breaks = 0  # pools in a row that broke before finishing any job
        try:
            while True:
                for i, job in queue:
                    running[pool.submit(call, episode, job)] = i
                    if len(running) >= 2 * self.workers:
                        break
                if not running:
                    break
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                broken = False
                for future in done:
                    i = running.pop(future)
                    try:
                        row = future.result()
                        idle_breaks = 0
                    except BrokenProcessPool as exc:
                        broken = True
                        row = error_row(jobs[i], f"a worker process died ({exc})")
                    yield i, row
                if broken:
                    for future in list(running):
                        i = running.pop(future)
                        yield i, error_row(jobs[i], "a worker process died (pool broken)")
                    pool.shutdown(wait=False, cancel_futures=True)
                    idle_breaks += 1
                    if idle_breaks >= 2:  # workers that cannot even start: stop, say why
                        raise BackendError("local worker processes keep dying before they "
                                           "finish a job (their error output is above)")
                    pool = self._pool()
            finished = True
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:
                _stop_workers(pool)


def _invoke(call: Call, episode: Callable[[Any], Row], job: Any) -> Row:
    """The Ray task: ``call(episode, job)`` (Ray remotes need a plain function; ``call``
    may be a ``functools.partial``)."""
    return call(episode, job)


class RayBackend:
    """One Ray task per job (``ray.remote`` + ``ray.wait``).

    ``address=None`` uses the Ray already initialised in this process (a test's
    ``ray.init(num_cpus=2)``) or starts a local one with ``workers`` CPUs for the
    run; ``"auto"`` or an address joins an existing cluster, whose CPUs set the
    parallelism. A task whose worker died is retried by Ray (``max_retries``),
    then recorded as an error row."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int = 1,
                 max_retries: int = 1) -> None:
        if workers < 1:
            raise BackendError(f"--workers must be at least 1, got {workers}")
        self.address = address
        self.workers = workers
        self.max_retries = max_retries
        self.init_seconds = 0.0

    @staticmethod
    def available() -> bool:
        try:
            import ray  # noqa: F401
        except ImportError:
            return False
        return True

    def _connect(self) -> bool:
        """Initialise Ray if needed; True when this backend started it (and shuts it down)."""
        try:
            import ray
        except ImportError:
            raise BackendError("the ray backend needs Ray: pip install 'bt-clutter[ray]'") from None
        if ray.is_initialized():
            return False
        start = time.perf_counter()
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                   "logging_level": logging.WARNING}
        try:
            if self.address is None:
                os.environ.update(single_threaded_env())  # the local workers inherit it
                ray.init(num_cpus=self.workers, **options)
            else:
                ray.init(address=self.address, **options)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise BackendError(f"cannot connect to Ray at {self.address!r}: {exc}") from None
        self.init_seconds = time.perf_counter() - start
        return True

    def run(self, call: Call, episode: Callable[[Any], Row], jobs: Sequence[Any],
            error_row: ErrorRow) -> Iterator[tuple[int, Row]]:
        import ray
        from ray.exceptions import RayError

        started = self._connect()
        task = ray.remote(num_cpus=1, max_retries=self.max_retries)(_invoke)
        pending: dict[Any, int] = {}
        try:
            # Ray queues the tasks and places them on the cluster's CPUs.
            pending = {task.remote(call, episode, job): i for i, job in enumerate(jobs)}
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    i = pending.pop(ref)
                    try:
                        row = ray.get(ref)
                    except RayError as exc:  # the worker died, or the task could not run
                        row = error_row(jobs[i], f"{type(exc).__name__}: {exc}"[:300])
                    yield i, row
        finally:
            for ref in pending:
                with contextlib.suppress(Exception):  # already finished or gone
                    ray.cancel(ref, force=True)
            if started:
                ray.shutdown()


def make_backend(name: str, workers: int = 1, address: str | None = None) -> Backend:
    """The backend named on the command line."""
    if name == "local":
        if address is not None:
            raise BackendError("--address needs --backend ray")
        return LocalBackend(workers)
    if name == "ray":
        if not RayBackend.available():
            raise BackendError("--backend ray needs Ray: pip install 'bt-clutter[ray]'")
        return RayBackend(address, workers)
    if name == "inline":
        return InlineBackend()
    raise BackendError(f"unknown backend {name!r}; expected local or ray")

