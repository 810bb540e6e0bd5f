"""Progress of a sweep on stderr: done, failed, remaining, episodes per minute and an ETA.

On a terminal a rich progress bar redraws in place; into a file or a pipe
(CI logs, ``nohup``) a plain line is written every 10 % and at least every
minute, so logs stay readable. stdout stays free for the results.

The rate counts only the episodes finished by *this* process, from its start
(jobs resumed from an earlier run are done but took no time here), so with
20-45 s episodes the figure settles after a few completions instead of
jumping with rich's 30 s sliding window.

    >>> import io
    >>> out = io.StringIO()
    >>> with SweepProgress(2, "demo", stream=out, clock=iter([0.0, 30.0, 60.0, 60.0]).__next__) as bar:
    ...     bar.advance()
    ...     bar.advance(failed=True)
    >>> out.getvalue().splitlines()[-1]
    'demo: 2/2 done, 1 failed, 0 remaining, 2.0 episodes/min, ETA 0s'
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

PLAIN_EVERY_S = 60.0


def format_duration(seconds: float) -> str:
    """``1h02m``, ``3m05s``, ``42s``; ``?`` when unknown."""
    if not math.isfinite(seconds) or seconds < 0:
        return "?"
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


class SweepProgress:
    """Counts finished jobs out of ``total`` (``done`` of them finished before this run)."""

    def __init__(self, total: int, label: str = "episodes", *, done: int = 0, failed: int = 0,
                 enabled: bool = True, stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.total = max(0, total)
        self.label = label
        self.done = done
        self.failed = failed
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self._clock = clock
        self._started = clock()
        self._resumed = done
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile = -1
        self._last_line = self._started
        self._rich: Any = None
        self._task: Any = None

    # -- figures -----------------------------------------------------------------------

    @property
    def remaining(self) -> int:
        return max(0, self.total - self.done)

    def rate_per_min(self, now: float | None = None) -> float:
        """Episodes finished by this process per minute of its wall time."""
        elapsed = (self._clock() if now is None else now) - self._started
        ran = self.done - self._resumed
        return 60.0 * ran / elapsed if elapsed > 0 and ran > 0 else math.nan

    def eta_s(self, now: float | None = None) -> float:
        if self.remaining == 0:
            return 0.0
        rate = self.rate_per_min(now)
        return 60.0 * self.remaining / rate if rate > 0 else math.nan

    def status(self, now: float | None = None) -> str:
        now = self._clock() if now is None else now
        rate = self.rate_per_min(now)
        shown = f"{rate:.1f}" if math.isfinite(rate) else "?"
        return (f"{self.done}/{self.total} done, {self.failed} failed, {self.remaining} "
                f"remaining, {shown} episodes/min, ETA {format_duration(self.eta_s(now))}")

    # -- drawing ---------------------------------------------------------------------

    def __enter__(self) -> SweepProgress:
        if self.enabled and self._tty:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn

            self._rich = Progress(TextColumn("{task.description}"), BarColumn(),
                                  TextColumn("{task.fields[status]}"),
                                  console=Console(file=self.stream), transient=False)
            self._rich.start()
            self._task = self._rich.add_task(self.label, total=self.total or None,
                                             completed=self.done, status=self.status())
        elif self.enabled and self.done:
            self._plain(force=True)
        return self

    def advance(self, failed: bool = False, note: str = "") -> None:
        """One more job finished (``failed``: it raised and was recorded as an error)."""
        self.done = min(self.total, self.done + 1)
        self.failed += int(failed)
        if not self.enabled:
            return
        if self._rich is not None:
            status = self.status() + (f"  {note}" if note else "")
            self._rich.update(self._task, completed=self.done, status=status)
        else:
            self._plain()

    def _plain(self, force: bool = False) -> None:
        now = self._clock()
        decile = int(10 * self.done / self.total) if self.total else 10
        due = (force or decile != self._last_decile or self.done == self.total
               or now - self._last_line >= PLAIN_EVERY_S)
        if not due:
            return
        self._last_decile, self._last_line = decile, now
        self.stream.write(f"{self.label}: {self.status(now)}\n")
        self.stream.flush()

    def __exit__(self, *exc: object) -> None:
        if self._rich is not None:
            self._rich.update(self._task, completed=self.done, status=self.status())
            self._rich.stop()
            self._rich = None
