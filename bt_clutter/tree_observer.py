"""Watch a tree after every tick: status transitions, events, recording.

The observer turns status changes into events (``started``, ``succeeded``,
``failed`` with the node's feedback message), counts transitions per node
(handy in tests, like BehaviorTree.CPP's TreeObserver) and, when recording,
logs the tree snapshot, per-node status scalars and changed blackboard keys.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import py_trees
from py_trees.common import Status

from bt_clutter.context import RunState

STATUS_CODE = {Status.INVALID: 0, Status.RUNNING: 1, Status.SUCCESS: 2, Status.FAILURE: 3}
_SCALAR_TYPES = (int, float, str, bool, type(None))


def entity_name(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in text)


def short_repr(value: Any, limit: int = 200) -> str:
    if isinstance(value, _SCALAR_TYPES):
        text = repr(value)
    elif isinstance(value, list | tuple):
        text = f"{type(value).__name__} of {len(value)}: " + repr(value)[:limit]
    else:
        summary = getattr(value, "summary", None)
        text = str(summary()) if callable(summary) else f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


class TreeObserver:
    def __init__(self, loaded: Any, run: RunState) -> None:
        self.root: py_trees.behaviour.Behaviour = loaded.root
        self.run = run
        self.nodes = list(self.root.iterate())
        self.paths = {}
        for index, node in enumerate(self.nodes):
            self.paths[node.id] = f"bt/status/{index:03d}_{entity_name(node.name)}"
        self.previous: dict[Any, Status] = {n.id: Status.INVALID for n in self.nodes}
        self.transitions: Counter[tuple[str, str]] = Counter()
        self._bb_seen: dict[str, tuple[int, str]] = {}

    def after_tick(self, tick: int) -> None:
        recorder = self.run.recorder
        for node in self.nodes:
            old, new = self.previous[node.id], node.status
            if old == new:
                continue
            self.previous[node.id] = new
            self.transitions[(node.name, new.value)] += 1
            kind = {Status.RUNNING: "started", Status.SUCCESS: "succeeded",
                    Status.FAILURE: "failed"}.get(new)
            if kind is not None:
                message = node.feedback_message if new == Status.FAILURE else ""
                self.run.event(node.name, kind, message)
            if recorder.enabled:
                recorder.scalar(self.paths[node.id], STATUS_CODE[new])
        if recorder.enabled:
            recorder.document("bt/tree", py_trees.display.unicode_tree(self.root, show_status=True))
            self._log_blackboard()

    def _log_blackboard(self) -> None:
        for key, value in py_trees.blackboard.Blackboard.storage.items():
            text = short_repr(value) if isinstance(value, _SCALAR_TYPES) else None
            stamp = (id(value), text or "")
            if self._bb_seen.get(key) == stamp:
                continue
            self._bb_seen[key] = stamp
            self.run.recorder.text(f"blackboard{key}", text if text is not None else short_repr(value))
