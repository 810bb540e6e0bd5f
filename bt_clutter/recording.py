"""The rerun timeline of a run.

A :class:`Recorder` owns one ``rerun.RecordingStream`` saved to an ``.rrd``
file, with two timelines: ``tick`` (tree ticks) and ``sim_time`` (simulated
seconds). Entity paths used across the project:

========================  ==================================================
``bt/tree``               text snapshot of the tree with each node's status
``bt/events``             node started / succeeded / failed (with reason)
``bt/status/<node>``      status code per node (scalar: 0 invalid .. 3 failure)
``blackboard/<key>``      blackboard keys that changed this tick
``world/...``             camera, clouds, regions, beliefs, grid (by the world)
``metrics/<name>``        task metrics over time
========================  ==================================================

When no path is given, :class:`NullRecorder` makes every call a no-op, so
nodes and worlds log unconditionally.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


class NullRecorder:
    """A recorder that records nothing."""

    enabled = False
    path: Path | None = None

    def set_time(self, tick: int, sim_time: float) -> None: ...
    def text(self, path: str, text: str, level: str = "INFO") -> None: ...
    def document(self, path: str, text: str) -> None: ...
    def scalar(self, path: str, value: float) -> None: ...
    def image(self, path: str, rgb: np.ndarray) -> None: ...
    def depth(self, path: str, depth: np.ndarray, meter: float = 1.0) -> None: ...
    def points(self, path: str, positions: np.ndarray, colors: Any = None,
               radii: float | None = None) -> None: ...
    def boxes(self, path: str, centers: Any, half_sizes: Any, labels: Sequence[str] | None = None,
              colors: Any = None, quaternions: Any = None) -> None: ...
    def strips(self, path: str, strips: Sequence[np.ndarray], colors: Any = None) -> None: ...
    def clear(self, path: str) -> None: ...
    def flush(self) -> None: ...
    def close(self) -> None: ...


class Recorder(NullRecorder):
    """Records to ``path`` (an ``.rrd`` file) through its own RecordingStream."""

    enabled = True

    def __init__(self, path: str | Path, application_id: str = "bt-clutter") -> None:
        import rerun as rr

        self._rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.stream = rr.RecordingStream(application_id)
        self.stream.save(str(self.path))

    def set_time(self, tick: int, sim_time: float) -> None:
        self.stream.set_time("tick", sequence=int(tick))
        self.stream.set_time("sim_time", duration=float(sim_time))

    def text(self, path: str, text: str, level: str = "INFO") -> None:
        self.stream.log(path, self._rr.TextLog(text, level=level))

    def document(self, path: str, text: str) -> None:
        self.stream.log(path, self._rr.TextDocument(text))

    def scalar(self, path: str, value: float) -> None:
        self.stream.log(path, self._rr.Scalars(float(value)))

    def image(self, path: str, rgb: np.ndarray) -> None:
        self.stream.log(path, self._rr.Image(np.ascontiguousarray(rgb)))

    def depth(self, path: str, depth: np.ndarray, meter: float = 1.0) -> None:
        self.stream.log(path, self._rr.DepthImage(np.ascontiguousarray(depth), meter=meter))

    def points(self, path: str, positions: np.ndarray, colors: Any = None,
               radii: float | None = None) -> None:
        self.stream.log(path, self._rr.Points3D(positions, colors=colors, radii=radii))

    def boxes(self, path: str, centers: Any, half_sizes: Any, labels: Sequence[str] | None = None,
              colors: Any = None, quaternions: Any = None) -> None:
        """Boxes with their centres, half sizes and (optionally) rotations as xyzw quaternions."""
        self.stream.log(
            path, self._rr.Boxes3D(centers=centers, half_sizes=half_sizes, labels=labels,
                                   colors=colors, quaternions=quaternions)
        )

    def strips(self, path: str, strips: Sequence[np.ndarray], colors: Any = None) -> None:
        self.stream.log(path, self._rr.LineStrips3D(strips, colors=colors))

    def clear(self, path: str) -> None:
        self.stream.log(path, self._rr.Clear(recursive=True))

    def flush(self) -> None:
        self.stream.flush()

    def close(self) -> None:
        self.stream.flush()
        self.stream.disconnect()
