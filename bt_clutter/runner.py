"""Run a loaded tree against a world: the tick loop, its guards and its summary.

One tick of the tree is one control step: a running primitive advances the
world's simulated clock inside its ``execute`` generator; a tick in which
nothing moved still advances the clock by ``IDLE_DT`` (through the world's
``idle`` when it has one), so waits and timeouts always progress and a seed
fixes the whole run.

Guarantees the CLI relies on:

* an exception inside a node becomes that node's FAILURE with the error in the
  event log and the recording, not a crash;
* Ctrl-C interrupts the tree (running primitives are terminated and halt the
  robot), and the summary and recording are still written;
* the run ends: on the root's SUCCESS/FAILURE, or at ``max_ticks``.
"""

from __future__ import annotations

import json
import sys
import time
import traceback
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from bt_clutter.context import Context, RunState
from bt_clutter.loader import LoadedTree, load_tree
from bt_clutter.recording import NullRecorder, Recorder
from bt_clutter.registry import Registry, default_registry
from bt_clutter.tree_observer import TreeObserver

IDLE_DT = 0.05
DEFAULT_MAX_TICKS = 200_000

class RunError(Exception):
    """A run could not start (bad world parameters, missing world)."""


def _guard(behaviour: py_trees.behaviour.Behaviour, ctx: Context) -> None:
    """Make exceptions in ``initialise``/``update`` a FAILURE with the error recorded."""
    original_initialise, original_update = behaviour.initialise, behaviour.update
    state: dict[str, BaseException | None] = {"error": None}

    def report(exc: Exception, where: str) -> str:
        message = f"{type(exc).__name__} in {where}: {exc}"
        ctx.event(behaviour.name, "error", message)
        ctx.recorder.text("bt/errors", message + "\n" + traceback.format_exc(limit=8),
                          level="ERROR")
        return message

    def initialise() -> None:
        state["error"] = None
        try:
            original_initialise()
        except Exception as exc:
            state["error"] = exc
            behaviour.feedback_message = report(exc, "initialise")

    def update() -> Status:
        if state["error"] is not None:
            return Status.FAILURE
        try:
            return original_update()
        except Exception as exc:
            behaviour.feedback_message = report(exc, "update")
            return Status.FAILURE

    behaviour.initialise = initialise  # type: ignore[method-assign]
    behaviour.update = update  # type: ignore[method-assign]


def make_world(loaded: LoadedTree, scene: Any, seed: int, gui: bool,
               world_params: Mapping[str, Any] | None) -> Any:
    if loaded.world_type is None:
        raise RunError(f"{loaded.path}: the tree names no world (add 'world: {{type: ...}}')")
    entry = loaded.ctx.run.registry.get("world", loaded.world_type)
    assert entry is not None  # checked when the tree loaded
    params = dict(loaded.world_params)
    for key, value in (world_params or {}).items():
        if key not in entry.params:
            known = ", ".join(entry.params) or "none"
            raise RunError(f"world {loaded.world_type!r} has no parameter {key!r}; "
                           f"its parameters: {known}")
        error = entry.params[key].check(value)
        if error:
            raise RunError(f"world {loaded.world_type!r}: parameter {key!r} {error}")
        params[key] = value
    return entry.target(scene, seed, gui=gui, **params)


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


def summarise(loaded: LoadedTree, run: RunState, status: str, reason: str, ticks: int,
              wall: float, seed: int, record: str | None) -> dict[str, Any]:
    world = run.world
    metrics: dict[str, Any] = dict(world.metrics()) if world is not None else {}
    for name, value in run.metrics.items():
        metrics.setdefault(name, value)
    sim_time = run.clock.now
    executions = 0
    primitive_failures = 0
    names: Mapping[str, str] = getattr(world, "slot_metrics", {})
    for slot, stats in run.primitive_stats.items():
        executions += stats["executions"]
        primitive_failures += sum(v for k, v in stats["failures"].items() if k != "no_target")
        metrics.setdefault(names.get(slot, f"{slot}_executions"), stats["executions"])
    for slot in loaded.bindings:
        metrics.setdefault(names.get(slot, f"{slot}_executions"), 0)
    metrics.setdefault("manipulations", executions)
    metrics.setdefault("failures", primitive_failures)
    metrics["sim_time_s"] = round(sim_time, 4)
    metrics["wall_time_s"] = round(wall, 3)
    return {
        "tree": loaded.name,
        "tree_file": str(loaded.path),
        "world": loaded.world_type,
        "seed": seed,
        "status": status,
        "reason": reason,
        "ticks": ticks,
        "sim_time_s": round(sim_time, 4),
        "wall_time_s": round(wall, 3),
        "real_time_factor": round(sim_time / wall, 2) if wall > 0 else None,
        "metrics": metrics,
        "primitives": run.primitive_stats,
        "events": len(run.events),
        "recording": record,
    }


class Progress:
    """One status line on stderr, refreshed at most twice a second."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.last = 0.0

    def update(self, tick: int, run: RunState, root: py_trees.behaviour.Behaviour,
               force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self.last < (0.5 if self.tty else 10.0):
            return
        self.last = now
        tip = root.tip()
        line = f"tick {tick:6d}  sim {run.clock.now:8.1f} s  {tip.name if tip else '-'}"
        if self.tty:
            sys.stderr.write("\r" + line[:100].ljust(100))
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()

    def done(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")


def run_tree(tree_path: str | Path, *, scene: Any = None, seed: int = 0,
             params: Mapping[str, Any] | None = None,
             world_params: Mapping[str, Any] | None = None,
             primitives: Mapping[str, str] | None = None, max_ticks: int | None = None,
             record: str | Path | None = None, json_path: str | Path | None = None,
             gui: bool = False, progress: bool = False,
             on_tick: Callable[[int, LoadedTree], None] | None = None,
             registry: Registry | None = None) -> dict[str, Any]:
    """Load ``tree_path``, build its world and tick it to the end; return the summary.

    ``registry`` supplies node types, primitives, worlds and pipelines (default:
    the installed plugins').

    Raises :class:`~bt_clutter.yamlsrc.SourceFileError` for an invalid tree or
    scene file and :class:`RunError` when the run cannot start.
    """
    py_trees.blackboard.Blackboard.clear()
    recorder: NullRecorder = Recorder(record) if record else NullRecorder()
    run = RunState(rng=np.random.default_rng(seed), recorder=recorder,
                   registry=registry or default_registry())
    world = None
    try:
        loaded = load_tree(tree_path, params=params, primitives=primitives, run=run)
        world = make_world(loaded, scene, seed, gui, world_params)
        run.attach_world(world)
        return _tick_loop(loaded, run, seed, max_ticks or DEFAULT_MAX_TICKS,
                          str(record) if record else None, json_path, progress, on_tick)
    finally:
        if world is not None:
            world.close()
        recorder.close()


def _tick_loop(loaded: LoadedTree, run: RunState, seed: int, max_ticks: int,
               record: str | None, json_path: str | Path | None, progress: bool,
               on_tick: Callable[[int, LoadedTree], None] | None) -> dict[str, Any]:
    root = loaded.root
    ctx = loaded.ctx
    loaded.seed_blackboard()
    for behaviour in root.iterate():
        # py_trees' own behaviours are trusted library code; guarding them would
        # only add a frame per tick. Project and plugin nodes are guarded.
        if not type(behaviour).__module__.startswith("py_trees."):
            _guard(behaviour, ctx)
    root.setup_with_descendants()
    observer = TreeObserver(loaded, run)
    bar = Progress(progress)
    started = time.perf_counter()
    status, reason, tick = "max_ticks", f"stopped after {max_ticks} ticks", 0
    try:
        for tick in range(1, max_ticks + 1):
            run.tick = tick
            before = run.clock.now
            run.recorder.set_time(tick, before)
            try:
                root.tick_once()
            except Exception as exc:  # outside any node (a composite's own logic)
                ctx.event(root.name, "error", f"{type(exc).__name__}: {exc}")
                status, reason = "error", f"{type(exc).__name__}: {exc}"
                break
            if run.clock.now == before:
                run.world.idle(IDLE_DT)
            observer.after_tick(tick)
            if on_tick is not None:
                on_tick(tick, loaded)
            bar.update(tick, run, root)
            if root.status in (Status.SUCCESS, Status.FAILURE):
                status = root.status.value.lower()
                reason = "" if root.status == Status.SUCCESS else failure_reason(root)
                break
    except KeyboardInterrupt:
        root.stop(Status.INVALID)
        ctx.event(root.name, "interrupted", "Ctrl-C: tree halted")
        observer.after_tick(tick)
        status, reason = "interrupted", "interrupted by the user (Ctrl-C)"
    bar.done()
    wall = time.perf_counter() - started
    summary = summarise(loaded, run, status, reason, tick, wall, seed, record)
    for name, value in summary["metrics"].items():
        if isinstance(value, int | float) and not isinstance(value, bool):
            run.recorder.scalar(f"metrics/{name}", value)
    run.recorder.document("summary", json.dumps(summary, indent=2, default=str))
    if json_path:
        Path(json_path).parent.mkdir(parents=True, exist_ok=True)
        Path(json_path).write_text(json.dumps(summary, indent=2, default=str) + "\n")
    return summary
