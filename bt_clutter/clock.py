"""The simulated clock every timeout, delay and metric counts.

Worlds own a :class:`SimClock` and advance it when they step their physics;
nothing in the executive reads the wall clock to decide anything, so the same
seed gives the same run tick for tick.

    >>> clock = SimClock()
    >>> clock.advance(0.5)
    >>> clock.now
    0.5
"""

from __future__ import annotations


class SimClock:
    """Monotonic simulated time in seconds."""

    def __init__(self, start: float = 0.0) -> None:
        self._now = float(start)

    @property
    def now(self) -> float:
        return self._now

    def advance(self, dt: float) -> None:
        if dt < 0:
            raise ValueError(f"simulated time cannot run backwards (dt={dt})")
        self._now += dt

    def __repr__(self) -> str:
        return f"SimClock(now={self._now:.4f})"
