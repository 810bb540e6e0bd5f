"""Run a loaded tree against a world: the tick loop, its guards and its summary.

One tick of the tree is one control step: a running primitive advances the
world's simulated clock inside its ``execute`` generator; a tick in which
nothing moved still advances the clock by ``IDLE_DT`` (through the world's
``idle``), so waits and timeouts always progress and a seed fixes the whole run:
every random choice draws from a named stream of it (:mod:`bt_clutter.seeds`; the
scene generators, perception's RANSAC, the camera's depth noise, each sampling node),
which ``pins`` may fix.

Guarantees the CLI relies on:

* everything that can be wrong with the input is found before the first tick
  (the tree, its parameters, the world's parameters, node setup, output paths);
* an exception inside any node becomes that node's FAILURE with the error in the
  event log and the recording, not a crash (:mod:`bt_clutter.guards`);
* an interrupt (Ctrl-C, or SIGTERM through the CLI) halts the tree (running
  primitives are terminated and halt the robot), and the summary and recording
  are still written; the recording is flushed every ``FLUSH_INTERVAL`` seconds,
  so a killed run loses at most that much;
* an output that cannot be written (a full disk: the recording, the ``--json``
  summary) ends the run with status ``error`` and a reason naming the file; the
  tree is halted as on an interrupt, what was written is kept, and no flush or
  close waits longer than its bound (:mod:`bt_clutter.watchdog`);
* the run ends: on the root's SUCCESS/FAILURE, or after ``max_ticks`` ticks.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status

from bt_clutter import environment
from bt_clutter.context import RunState
from bt_clutter.contracts import World, satisfies
from bt_clutter.guards import guard_tree
from bt_clutter.loader import LoadedTree, load_tree
from bt_clutter.progress import Progress, outer_loop
from bt_clutter.recording import NullRecorder, Recorder, Sinks, default_blueprint
from bt_clutter.registry import Registry, default_registry
from bt_clutter.seeds import SENSOR, PinError, Streams
from bt_clutter.tree_observer import TreeObserver
from bt_clutter.watchdog import WriterTimeout, bounded
from bt_clutter.yamlsrc import Problem, SourceFileError

IDLE_DT = 0.05
DEFAULT_MAX_TICKS = 200_000
FLUSH_INTERVAL = 1.0  # wall seconds between flushes of the recording to disk
WRITE_SECONDS = 30.0  # bound on writing the --json summary


class RunError(Exception):
    """A run could not start (bad options, a world that cannot be built)."""


class OutputFailed(Exception):
    """An output of the run (the recording) can no longer be written; ends the run."""


class Interrupted(KeyboardInterrupt):
    """Stops a run like Ctrl-C; ``reason`` says what stopped it (e.g. SIGTERM)."""

    def __init__(self, reason: str = "interrupted by the user (Ctrl-C)") -> None:
        super().__init__(reason)
        self.reason = reason


def check_output(path: str | Path | None, option: str) -> None:
    """Raise RunError unless ``path`` can be written (checked before the run, so a long
    run is not lost to a bad path at its end). Missing parent folders are created."""
    if path is None:
        return
    target = Path(path)
    if target.is_dir():
        raise RunError(f"{option} {path}: is a directory; give a file name")
    existed = target.exists()
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with open(target, "ab"):
            pass
    except OSError as exc:
        raise RunError(f"{option} {path}: cannot write there ({exc.strerror})") from None
    if not existed:
        target.unlink(missing_ok=True)


MAX_ERROR_MESSAGES = 5  # in the summary; every error is in the event log


def make_world(loaded: LoadedTree, scene: Any, seed: int, gui: bool) -> World:
    """The tree's world, its scene generated from ``seed`` (the ``scene`` stream's)."""
    if loaded.world_type is None:
        raise RunError(f"{loaded.path}: the tree names no world (add 'world: {{type: ...}}')")
    entry = loaded.ctx.run.registry.get("world", loaded.world_type)
    assert entry is not None  # checked when the tree loaded
    try:
        world = entry.target(scene, seed, gui=gui, **loaded.world_params)
    except (ValueError, TypeError) as exc:
        raise RunError(f"world {loaded.world_type!r} could not be built: {exc}") from None
    missing = [c.__name__ for c in entry.provides if not satisfies(world, c)]
    if missing:  # the loader trusted the declaration: a world that breaks it is a bug
        world.close()
        raise RunError(f"world {loaded.world_type!r} declares {', '.join(missing)} but the "
                       f"world it built ({type(world).__name__}) does not have it")
    return world


def setup_nodes(loaded: LoadedTree) -> None:
    """Run every node's ``setup``; a failure is a problem at the node's position."""
    problems = []
    for node in loaded.root.iterate():
        try:
            node.setup()
        except Exception as exc:
            info = loaded.info.get(id(node))
            where = (info.file, info.line, info.col) if info else (str(loaded.path), 1, 1)
            problems.append(Problem(*where, f"node {loaded.paths.get(id(node), node.name)!r} "
                                            f"failed its setup: {type(exc).__name__}: {exc}"))
    if problems:
        raise SourceFileError(problems)


def failure_reason(root: py_trees.behaviour.Behaviour) -> str:
    """The deepest non-empty feedback message along the failing branch.

    A composite whose failure is its own (``failure_cause()`` returns None, as
    ``repeat_until`` does when it runs out of iterations) ends the descent.
    """
    node: py_trees.behaviour.Behaviour | None = root
    reason = root.feedback_message
    while node is not None:
        cause = getattr(node, "failure_cause", None)
        if callable(cause):
            node = cause()
        else:
            failed = [c for c in getattr(node, "children", []) if c.status == Status.FAILURE]
            node = failed[-1] if failed else None
        if node is not None and node.feedback_message:
            reason = node.feedback_message
    return reason


def success_reason(root: py_trees.behaviour.Behaviour) -> str:
    """Why the root succeeded: its own message (``repeat_until``: which condition held),
    else the name of the root."""
    return root.feedback_message or f"{' '.join(root.name.split())} succeeded"


def summarise(loaded: LoadedTree, run: RunState, status: str, reason: str, ticks: int,
              wall: float, seed: int, record: str | None) -> dict[str, Any]:
    pins = dict(run.streams.pins)
    world = run.world
    metrics: dict[str, Any] = dict(world.metrics()) if world is not None else {}
    for name, value in run.metrics.items():
        metrics.setdefault(name, value)
    sim_time = run.clock.now
    executions = 0
    primitive_failures = 0
    crashes = 0
    names: Mapping[str, str] = getattr(world, "slot_metrics", {})
    for slot, stats in run.primitive_stats.items():
        # A primitive that moves no object (tabletop.clear_view) is no manipulation.
        if getattr(run.primitives.get(slot), "manipulates", True):
            executions += stats["executions"]
        primitive_failures += sum(v for k, v in stats["failures"].items() if k != "no_target")
        crashes += stats["failures"].get("error", 0)
        metrics.setdefault(names.get(slot, f"{slot}_executions"), stats["executions"])
    for slot in loaded.bindings:
        metrics.setdefault(names.get(slot, f"{slot}_executions"), 0)
    metrics.setdefault("manipulations", executions)
    if "failures" in metrics:
        metrics["failures"] += crashes  # the world's definition plus primitives that crashed
    else:
        metrics["failures"] = primitive_failures
    metrics["sim_time_s"] = round(sim_time, 4)
    metrics["wall_time_s"] = round(wall, 3)
    primitives = {slot: {**stats, "implementation": loaded.bindings.get(slot, "?")}
                  for slot, stats in run.primitive_stats.items()}
    for slot, spec in loaded.bindings.items():
        primitives.setdefault(slot, {"implementation": spec, "executions": 0, "successes": 0,
                                     "failures": {}, "plan_failures": 0})
    return {
        "tree": loaded.name,
        "tree_file": str(loaded.path),
        "world": loaded.world_type,
        "scene": getattr(world, "scene_name", None),
        "seed": seed,
        **({"pins": pins} if pins else {}),
        "status": status,
        "reason": reason,
        "ticks": ticks,
        "sim_time_s": round(sim_time, 4),
        "wall_time_s": round(wall, 3),
        "real_time_factor": round(sim_time / wall, 2) if wall > 0 else None,
        "bindings": dict(loaded.bindings),
        "params": dict(loaded.params),
        "metrics": metrics,
        "primitives": primitives,
        "events": len(run.events),
        "errors": run.errors,
        # the first exceptions caught in nodes, as the user must see them (the recording
        # holds their tracebacks under bt/errors)
        "error_messages": [f"tick {e.tick}, {e.node}: {e.message}" for e in run.events
                           if e.kind == "error"][:MAX_ERROR_MESSAGES],
        "recording": record,
        "environment": environment.describe(),
    }


def run_tree(tree_path: str | Path, *, scene: Any = None, seed: int = 0,
             params: Mapping[str, Any] | None = None,
             world_params: Mapping[str, Any] | None = None, world_type: str | None = None,
             primitives: Mapping[str, str] | None = None, max_ticks: int | None = None,
             record: str | Path | None = None, json_path: str | Path | None = None,
             gui: bool = False, progress: bool = False,
             on_tick: Callable[[int, LoadedTree], None] | None = None,
             registry: Registry | None = None,
             pins: Mapping[str, Any] | None = None,
             live: Sinks | None = None) -> dict[str, Any]:
    """Load ``tree_path``, build its world and tick it to the end; return the summary.

    ``registry`` supplies node types, primitives, worlds and pipelines (default:
    the installed plugins'). ``world_type`` replaces the tree's world (``--world``).
    ``seed`` names every random stream of the run; ``pins`` fixes some of them
    (:func:`bt_clutter.seeds.parse_pins`: ``{"perception": 0}``, ``--pin``).
    ``live`` streams the run to viewers as it goes (``--view``, ``--serve-web``,
    ``--connect``), with or without a ``record`` file.
    ``max_ticks`` must be positive (default
    ``DEFAULT_MAX_TICKS``).

    Raises :class:`~bt_clutter.yamlsrc.SourceFileError` for an invalid tree or
    scene file and :class:`RunError` when the run cannot start.
    """
    if max_ticks is not None and max_ticks <= 0:
        raise RunError(f"max ticks must be a positive number of ticks, got {max_ticks}")
    if seed < 0:
        raise RunError(f"the seed must be a non-negative integer, got {seed}")
    try:
        streams = Streams(seed, pins)
    except PinError as exc:
        raise RunError(str(exc)) from None
    check_output(json_path, "--json")
    check_output(record, "--record")
    py_trees.blackboard.Blackboard.clear()
    run = RunState(streams=streams, registry=registry or default_registry())
    world = None
    recorder: NullRecorder = NullRecorder()
    try:
        loaded = load_tree(tree_path, params=params, primitives=primitives,
                           world_params=world_params, world=world_type, run=run)
        run.bindings = dict(loaded.bindings)
        setup_nodes(loaded)
        world = make_world(loaded, scene, streams.scene_seed, gui)
        seed_sensor = getattr(world, "seed_sensor", None)  # a world with sensor noise
        if callable(seed_sensor):
            seed_sensor(streams.generator(SENSOR))
        run.attach_world(world)
        if record or (live is not None and live.live):
            blueprint = getattr(world, "blueprint", None)
            layout = blueprint() if callable(blueprint) else default_blueprint()
            try:
                recorder = Recorder(record, blueprint=layout, flush_interval=FLUSH_INTERVAL,
                                    sinks=live)
            except Exception as exc:  # rerun could not open the file, a port in use, no viewer
                where = f"--record {record}: cannot write there" if record else \
                    "cannot stream to the viewer"
                raise RunError(f"{where} ({exc})") from None
            run.recorder = recorder
        return _tick_loop(loaded, run, seed, max_ticks or DEFAULT_MAX_TICKS,
                          str(record) if record else None, json_path, progress, on_tick,
                          explicit_max=max_ticks)
    finally:
        if world is not None:
            world.close()
        recorder.close()


def _report_error(run: RunState) -> Callable[[py_trees.behaviour.Behaviour, Exception, str], str]:
    def report(node: py_trees.behaviour.Behaviour, exc: Exception, where: str) -> str:
        message = f"{type(exc).__name__} in {where}: {exc}"
        event = run.event(node, "error", message)
        if run.recorder.enabled:
            run.recorder.set_time(event.tick, event.sim_time)
            trace = "".join(traceback.format_exception(exc, limit=-8))
            run.recorder.text("bt/errors", f"{event.node}: {message}\n{trace}", level="ERROR")
        return message

    return report


def _log_tick(run: RunState, logged: dict[str, int]) -> None:
    """Per tick, when recording: what the world logs every tick (the arm) and each
    slot's execution count as it changes (``metrics/<slot metric>``)."""
    log_tick = getattr(run.world, "log_tick", None)
    if callable(log_tick):
        log_tick(run.recorder)
    names: Mapping[str, str] = getattr(run.world, "slot_metrics", {})
    for slot, stats in run.primitive_stats.items():
        for key in ("executions", "successes"):
            count = stats[key]
            name = names.get(slot, f"{slot}_executions") if key == "executions" \
                else f"{slot}_successes"
            if logged.get(name) != count:
                logged[name] = count
                run.recorder.scalar(f"metrics/{name}", count)


def _tick_loop(loaded: LoadedTree, run: RunState, seed: int, max_ticks: int,
               record: str | None, json_path: str | Path | None, progress: bool,
               on_tick: Callable[[int, LoadedTree], None] | None,
               explicit_max: int | None = None) -> dict[str, Any]:
    root = loaded.root
    loaded.seed_blackboard()
    guard_tree(root, _report_error(run))
    observer = TreeObserver(loaded, run)
    loop = outer_loop(root)
    bar = Progress(progress, explicit_max)
    started = time.perf_counter()
    flushed = time.monotonic()
    slot_counts: dict[str, int] = {}
    status, reason, tick = "max_ticks", f"stopped after {max_ticks} ticks", 0
    try:
        for tick in range(1, max_ticks + 1):
            run.tick = tick
            before = run.clock.now
            run.recorder.set_time(tick, before)
            for node in root.tick():
                observer.ticked(node)
            if run.clock.now == before and run.world is not None:
                run.world.idle(IDLE_DT)
            observer.after_tick(tick)
            if run.recorder.enabled:
                _log_tick(run, slot_counts)
            if on_tick is not None:
                on_tick(tick, loaded)
            bar.update(tick, run.clock.now, root, run.world, loop)
            if run.recorder.enabled and time.monotonic() - flushed > FLUSH_INTERVAL:
                run.recorder.flush()
                flushed = time.monotonic()
            if run.recorder.failure is not None:
                raise OutputFailed(run.recorder.failure)
            if root.status in (Status.SUCCESS, Status.FAILURE):
                status = root.status.value.lower()
                reason = success_reason(root) if root.status == Status.SUCCESS \
                    else failure_reason(root)
                break
    except KeyboardInterrupt as interrupt:
        why = interrupt.reason if isinstance(interrupt, Interrupted) else \
            "interrupted by the user (Ctrl-C)"
        root.stop(Status.INVALID)
        run.event(root, "interrupted", f"{why}: tree halted")
        observer.after_tick(tick)
        status, reason = "interrupted", why
    except OutputFailed as failed:  # the recording cannot be written: stop, as on Ctrl-C
        root.stop(Status.INVALID)
        run.event(root, "error", f"{failed}: tree halted")
        observer.after_tick(tick)
        status, reason = "error", str(failed)
    except Exception as exc:  # outside any node: a bug in the executive itself
        run.event(root, "error", f"{type(exc).__name__}: {exc}")
        if run.recorder.enabled:
            run.recorder.text("bt/errors", traceback.format_exc(), level="ERROR")
        run.flush_events()
        status, reason = "error", f"{type(exc).__name__}: {exc}"
    finally:
        bar.close()
    wall = time.perf_counter() - started
    summary = summarise(loaded, run, status, reason, tick, wall, seed, record)
    recorder = run.recorder
    if recorder.enabled:
        recorder.set_time(tick, run.clock.now)
        # Every figure ends its time series at its final value, in the panel of its
        # scale (bt_clutter.recording.metric_group: counts, times, gains, samples).
        for name, value in summary["metrics"].items():
            if isinstance(value, int | float) and not isinstance(value, bool):
                recorder.scalar(f"metrics/{name}", value)
        recorder.document("summary", json.dumps(summary, indent=2, default=str))
        recorder.close()  # bounded; a failure at the end is the run's error too
        if recorder.failure is not None and summary["reason"] != recorder.failure:
            output_failed(summary, recorder.failure)
    if json_path:
        try:
            write_summary(Path(json_path), summary)
        except (OSError, WriterTimeout) as exc:
            output_failed(summary, f"--json {json_path}: cannot write the summary "
                                   f"({getattr(exc, 'strerror', None) or exc})")
    return summary


def output_failed(summary: dict[str, Any], message: str) -> None:
    """Mark ``summary`` as ended by an output that could not be written."""
    if summary["status"] == "error":
        summary["reason"] = f"{summary['reason']}; {message}"
    else:
        summary["reason"] = f"{message} (the tree had ended: {summary['status']}" + (
            f": {summary['reason']})" if summary["reason"] else ")")
        summary["status"] = "error"


def write_summary(path: Path, summary: dict[str, Any]) -> None:
    """Write the JSON summary whole or not at all (a temporary file renamed over
    ``path``), within ``WRITE_SECONDS``."""
    data = (json.dumps(summary, indent=2, default=str) + "\n").encode("utf-8")
    tmp = path.with_name(f".{path.name}.tmp")

    def write() -> None:
        try:
            with open(tmp, "wb") as fh:
                fh.write(data)
                fh.flush()
            os.replace(tmp, path)
        except OSError:
            tmp.unlink(missing_ok=True)
            raise

    bounded(write, WRITE_SECONDS, f"writing {path}")
