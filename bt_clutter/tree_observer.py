"""Watch a tree as it ticks: every status transition, in order, as it happens.

Like BehaviorTree.CPP's StatusChangeLogger, the observer is called back by the
nodes themselves: each node's ``initialise`` (it starts an execution) and
``stop`` (it completes, or is halted) are hooked, and the tick's stream of
nodes (``root.tick()`` yields each node after its update) shows when a node
goes RUNNING. From these it keeps:

* ``run.transitions``: every status change with the previous and new status,
  tick and sim time, in the order py_trees makes them (a for_each child that
  succeeds three times is three transitions);
* ``run.events``: the readable log, each line naming the node by its unique
  path: ``started`` (logged when the node starts, kept when it is still running
  at the end of that tick; a node that starts and completes within one tick
  gets one line), ``succeeded``, ``failed`` (with the node's reason),
  ``halted`` (a running node stopped by its parent), plus ``error`` and
  ``interrupted`` from the runner;
* when recording: the tree snapshot (``bt/tree``), the blackboard (each key
  under ``blackboard/<key>`` when its value changes, compared by value, and
  all keys in ``bt/blackboard``), and the events (``bt/events``).
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import py_trees
from py_trees.common import Status

from bt_clutter.context import RunState, Transition
from bt_clutter.snapshot import render_tree
from bt_clutter.values import as_text, fingerprint

_COMPLETED = {Status.SUCCESS: "succeeded", Status.FAILURE: "failed"}


def entity_name(text: str) -> str:
    """A rerun entity path part: letters, digits, ``_-.`` only."""
    return "".join(ch if ch.isalnum() or ch in "_-." else "_" for ch in text) or "_"


class TreeObserver:
    """Hooks a loaded tree's nodes and records what they do (see the module docstring)."""

    def __init__(self, loaded: Any, run: RunState) -> None:
        self.root: py_trees.behaviour.Behaviour = loaded.root
        self.run = run
        self.nodes = list(self.root.iterate())
        run.paths = dict(getattr(loaded, "paths", {}) or {})
        self.types = {key: info.type for key, info in getattr(loaded, "info", {}).items()}
        self.last: dict[int, Status] = {id(n): n.status for n in self.nodes}
        # Starts not yet known to matter: id(node) -> (seq, tick, sim time) of initialise.
        self.pending: dict[int, tuple[int, int, float]] = {}
        self.transitions: Counter[tuple[str, str]] = Counter()  # (path, status) -> count
        self._bb_seen: dict[str, str] = {}
        for node in self.nodes:
            self._hook(node)

    # ------------------------------------------------------------- callbacks
    def _hook(self, node: py_trees.behaviour.Behaviour) -> None:
        original_initialise, original_stop = node.initialise, node.stop
        key = id(node)

        def initialise() -> None:
            run = self.run
            self.pending[key] = (run.next_seq(), run.tick, run.clock.now)
            original_initialise()

        def stop(new_status: Status) -> None:
            old = node.status
            original_stop(new_status)
            self._stopped(node, key, old, new_status)

        node.initialise = initialise  # type: ignore[method-assign]
        node.stop = stop  # type: ignore[method-assign]

    def _record(self, node: py_trees.behaviour.Behaviour, old: Status, new: Status) -> None:
        path = self.run.node_path(node)
        self.run.transitions.append(Transition(self.run.tick, self.run.clock.now, path,
                                               old.name, new.name))
        self.transitions[(path, new.value)] += 1
        self.last[id(node)] = new

    def _stopped(self, node: py_trees.behaviour.Behaviour, key: int, old: Status,
                 new: Status) -> None:
        self.pending.pop(key, None)  # started and completed within one tick: one line
        if new in _COMPLETED:
            message = node.feedback_message if new == Status.FAILURE else ""
            self.run.event(node, _COMPLETED[new], message)
            self._record(node, old, new)
        elif old != new:  # INVALID: halted while running, or reset after completing
            if old == Status.RUNNING:
                self.run.event(node, "halted")
            self._record(node, old, new)

    def ticked(self, node: py_trees.behaviour.Behaviour) -> None:
        """Called for every node ``root.tick()`` yields (after the node's update)."""
        if node.status == Status.RUNNING:
            key = id(node)
            started = self.pending.pop(key, None)
            if started is not None:  # still running at the end of its tick: it started
                seq, tick, sim_time = started
                self.run.event(node, "started", seq=seq, tick=tick, sim_time=sim_time)
            if self.last.get(key) != Status.RUNNING:
                self._record(node, self.last.get(key, Status.INVALID), Status.RUNNING)

    # ------------------------------------------------------------- per tick
    def after_tick(self, tick: int) -> None:
        """End of a tick: record the events, the snapshot and the blackboard."""
        self.pending.clear()
        self.run.flush_events()
        recorder = self.run.recorder
        if recorder.enabled:
            recorder.set_time(tick, self.run.clock.now)
            recorder.document("bt/tree", self.snapshot())
            self._log_blackboard()

    def snapshot(self) -> str:
        return render_tree(self.root, self.types)

    def _log_blackboard(self) -> None:
        storage = py_trees.blackboard.Blackboard.storage
        changed = False
        for key, value in sorted(storage.items()):
            stamp = fingerprint(value)
            if self._bb_seen.get(key) == stamp:
                continue
            self._bb_seen[key] = stamp
            changed = True
            entity = "blackboard/" + "/".join(entity_name(p) for p in key.strip("/").split("/"))
            self.run.recorder.text(entity, as_text(value))
        if changed:
            lines = []
            for key, value in sorted(storage.items()):
                text = as_text(value)
                lines.append(f"{key}:" + ("\n" + _indent(text) if "\n" in text else f" {text}"))
            self.run.recorder.document("bt/blackboard", "\n".join(lines))


def _indent(text: str) -> str:
    return "\n".join("  " + line for line in text.splitlines())
