"""The live progress line of a run, on stderr.

    ⠹ tick  1234  sim 45.2 s  round 3  sorted 5/18, failures 1  │ pick_drop  0:00:12

On a terminal it is a rich progress display refreshed in place (with a bar when
the run has an explicit ``--max-ticks``); otherwise (a log file, CI) one plain
line every ``PLAIN_EVERY`` seconds, the first at once. The task's own progress
comes from the world (``World.progress()``, optional), the round from the
outermost ``repeat_until``: the runner knows no task.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import py_trees

PLAIN_EVERY = 10.0  # seconds between lines when stderr is not a terminal
REFRESH = 0.25  # seconds between updates of the terminal line


def outer_loop(root: py_trees.behaviour.Behaviour) -> Any:
    """The outermost node that counts iterations (``repeat_until``), if any."""
    queue = [root]
    while queue:
        node = queue.pop(0)
        if hasattr(node, "iterations") and hasattr(node, "max_iterations"):
            return node
        queue.extend(getattr(node, "children", []))
    return None


def status_text(tick: int, sim_time: float, root: py_trees.behaviour.Behaviour,
                world: Any, loop: Any) -> str:
    parts = [f"tick {tick:6d}", f"sim {sim_time:7.1f} s"]
    if loop is not None and loop.iterations:
        parts.append(f"round {loop.iterations}")
    report = getattr(world, "progress", None)
    if callable(report):
        text = report()
        if text:
            parts.append(str(text))
    tip = root.tip()
    parts.append(f"│ {' '.join(str(tip.name).split()) if tip else '-'}")
    return "  ".join(parts)


class Progress:
    """Shows :func:`status_text` while a run ticks; ``close()`` clears the live line."""

    def __init__(self, enabled: bool, max_ticks: int | None = None) -> None:
        self.enabled = enabled
        self.tty = enabled and sys.stderr.isatty()
        self.last = -1e9
        self._live: Any = None
        self._task: Any = None
        if self.tty:
            from rich.console import Console
            from rich.progress import BarColumn, SpinnerColumn, TextColumn, TimeElapsedColumn
            from rich.progress import Progress as RichProgress

            columns: list[Any] = [SpinnerColumn(), TextColumn("{task.description}")]
            if max_ticks is not None:
                columns.append(BarColumn(bar_width=20))
            columns.append(TimeElapsedColumn())
            self._live = RichProgress(*columns, console=Console(stderr=True), transient=True,
                                      auto_refresh=False)
            self._task = self._live.add_task("starting", total=max_ticks)
            self._live.start()

    def update(self, tick: int, sim_time: float, root: py_trees.behaviour.Behaviour,
               world: Any, loop: Any, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self.last < (REFRESH if self.tty else PLAIN_EVERY):
            return
        self.last = now
        text = status_text(tick, sim_time, root, world, loop)
        if self._live is not None:
            self._live.update(self._task, description=text, completed=tick)
            self._live.refresh()
        else:
            sys.stderr.write(text + "\n")
            sys.stderr.flush()

    def close(self) -> None:
        if self._live is not None:
            self._live.stop()
            self._live = None
