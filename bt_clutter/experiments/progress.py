"""A tiny progress bar on stderr, shared by the experiment commands.

Experiments run for minutes; a bar says how far they are without mixing into
stdout (which carries results). On a terminal the bar redraws in place; into a
file or pipe it writes a plain line every 10 % so logs stay readable.

    >>> import io
    >>> out = io.StringIO()
    >>> with Progress(2, "runs", stream=out) as bar:
    ...     bar.update()
    ...     bar.update()
    >>> out.getvalue().splitlines()[-1]
    'runs [##############################] 2/2'
"""

from __future__ import annotations

import sys
from typing import TextIO


class Progress:
    """Counts finished items out of ``total`` and draws ``label [###   ] done/total``."""

    def __init__(self, total: int, label: str = "", stream: TextIO | None = None,
                 width: int = 30, enabled: bool = True) -> None:
        self.total = max(0, total)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.enabled = enabled
        self.done = 0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_decile = -1

    def line(self, note: str = "") -> str:
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        bar = "#" * filled + " " * (self.width - filled)
        text = f"{self.label} [{bar}] {self.done}/{self.total}".lstrip()
        return f"{text} {note}" if note else text

    def update(self, n: int = 1, note: str = "") -> None:
        self.done = min(self.total, self.done + n)
        if not self.enabled:
            return
        if self._tty:
            self.stream.write("\r" + self.line(note))
        else:
            decile = int(10 * self.done / self.total) if self.total else 10
            if decile == self._last_decile and self.done != self.total:
                return
            self._last_decile = decile
            self.stream.write(self.line(note) + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self._tty:
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
