"""The rerun timeline of a run, and the viewer layout it opens with.

A :class:`Recorder` owns one ``rerun.RecordingStream`` saved to an ``.rrd``
file, with two timelines: ``tick`` (tree ticks) and ``sim_time`` (simulated
seconds), and a blueprint (the viewer's layout) sent with the recording, so
``rerun run.rrd`` opens on a usable layout. Entity paths used across the
project:

========================  ==================================================
``bt/tree``               text snapshot of the tree with each node's status
``bt/events``             node started / succeeded / failed / halted (with reason)
``bt/errors``             exceptions caught inside nodes, with a traceback
``bt/blackboard``         every blackboard key and its value
``blackboard/<key>``      one key, each time its value changes
``world/...``             camera, clouds, regions, beliefs, grid, arm (by the world)
``world/primitive/...``   the running primitive's plan: text, path, target
``metrics/<name>``        task metrics over time
========================  ==================================================

When no path is given, :class:`NullRecorder` makes every call a no-op, so
nodes and worlds log unconditionally.

A recording that cannot be written (a full disk, an I/O error) never raises
into the node that logs: the first failure is kept in :attr:`Recorder.failure`
(a one-line message), later calls do nothing, and the run loop ends the run on
it. Flush and close are bounded (:mod:`bt_clutter.watchdog`): rerun's stream
waits without end on a writer thread that died of a full disk. Labels of boxes and points are shown on
hover or selection only (``show_labels=False``): many at once overlap into
unreadable text.
"""

from __future__ import annotations

import errno
import os
import shutil
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from bt_clutter.watchdog import WriterTimeout, abandon, bounded

# rerun's file sink logs its own write errors to stderr; the run reports them once,
# in its summary (set before rerun is first imported; RUST_LOG set by the user wins).
os.environ.setdefault("RUST_LOG", "warn,re_log_encoding=off,re_sdk::recording_stream=off")
FLUSH_SECONDS = 10.0  # bound on one flush of the recording (a healthy disk takes ms)
CLOSE_SECONDS = 10.0  # bound on the final flush and close
FOOTER = b"RRF2FOOT"  # how an .rrd file of rerun 0.41 ends (rerun rrd verify wants it)


class NullRecorder:
    """A recorder that records nothing."""

    enabled = False
    path: Path | None = None
    failure: str | None = None  # why the recording stopped being written, if it did

    def set_time(self, tick: int, sim_time: float) -> None: ...
    def text(self, path: str, text: str, level: str = "INFO") -> None: ...
    def document(self, path: str, text: str, markdown: bool = False) -> None: ...
    def scalar(self, path: str, value: float | Sequence[float]) -> None: ...
    def image(self, path: str, rgb: np.ndarray) -> None: ...
    def depth(self, path: str, depth: np.ndarray, meter: float = 1.0) -> None: ...
    def points(self, path: str, positions: np.ndarray, colors: Any = None,
               radii: Any = None, labels: Sequence[str] | None = None) -> None: ...
    def boxes(self, path: str, centers: Any, half_sizes: Any, labels: Sequence[str] | None = None,
              colors: Any = None, quaternions: Any = None, solid: bool = False,
              static: bool = False) -> None: ...
    def strips(self, path: str, strips: Sequence[np.ndarray], colors: Any = None,
               radii: Any = None) -> None: ...
    def transform(self, path: str, translation: Any, quaternion: Any = None) -> None: ...
    def pinhole(self, path: str, focal_length: float, width: int, height: int,
                opengl: bool = True, image_plane_distance: float | None = None) -> None: ...
    def mesh(self, path: str, vertices: np.ndarray, triangles: np.ndarray,
             color: Any = None, normals: np.ndarray | None = None) -> None: ...
    def clear(self, path: str) -> None: ...
    def flush(self) -> None: ...
    def close(self) -> None: ...


class Recorder(NullRecorder):
    """Records to ``path`` (an ``.rrd`` file) through its own RecordingStream."""

    enabled = True
    path: Path

    def __init__(self, path: str | Path, application_id: str = "bt-clutter",
                 blueprint: Any = None, flush_interval: float = 2.0) -> None:
        import rerun as rr

        self._rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # Batches of up to ``flush_interval`` seconds: a killed run loses at most that
        # much, and the file holds few, large chunks (the viewer loads it faster than
        # rerun's default 200 ms batches).
        batching = rr.ChunkBatcherConfig(flush_tick=flush_interval, flush_num_bytes=64 << 20,
                                         flush_num_rows=1 << 40)
        self.stream: Any = rr.RecordingStream(application_id, batcher_config=batching)
        self.failure: str | None = None
        self._closed = False
        self.stream.save(str(self.path), default_blueprint=blueprint)

    def _failed(self, exc: BaseException) -> None:
        """Keep the first failure; from now on every call does nothing. The failed
        stream is kept (never closed: its close would block on the dead writer)."""
        if self.failure is None:
            self.failure = f"--record {self.path}: {self._cause(exc)}; the file keeps what " \
                           "was written before (recover it with `rerun rrd optimize`)"
            self._failed_stream = self.stream
            self.stream = _Discard()
            # rerun's exit hook, or dropping the stream, would wait on the dead writer
            abandon(f"the recording stream of {self.path}")

    def _cause(self, exc: BaseException) -> str:
        try:
            full = shutil.disk_usage(self.path.parent).free == 0
        except OSError:
            full = False
        if full or (isinstance(exc, OSError) and exc.errno == errno.ENOSPC):
            return "cannot write the recording: no space left on device"
        if isinstance(exc, WriterTimeout):
            return f"cannot write the recording: {exc}"
        return f"cannot write the recording ({getattr(exc, 'strerror', None) or exc})"

    def _log(self, path: str, item: Any, static: bool = False) -> None:
        # Only the stream's own errors are the recording's: an archetype built from bad
        # data raises before this, into the node that logs it, as before.
        try:
            self.stream.log(path, item, static=static)
        except Exception as exc:  # rerun raises RuntimeError once its writer died
            self._failed(exc)

    def set_time(self, tick: int, sim_time: float) -> None:
        try:
            self.stream.set_time("tick", sequence=int(tick))
            self.stream.set_time("sim_time", duration=float(sim_time))
        except Exception as exc:
            self._failed(exc)

    def text(self, path: str, text: str, level: str = "INFO") -> None:
        self._log(path, self._rr.TextLog(text, level=level))

    def document(self, path: str, text: str, markdown: bool = False) -> None:
        media = "text/markdown" if markdown else None
        self._log(path, self._rr.TextDocument(text, media_type=media))

    def scalar(self, path: str, value: float | Sequence[float]) -> None:
        self._log(path, self._rr.Scalars(np.atleast_1d(np.asarray(value, dtype=float))))

    def image(self, path: str, rgb: np.ndarray) -> None:
        self._log(path, self._rr.Image(np.ascontiguousarray(rgb)))

    def depth(self, path: str, depth: np.ndarray, meter: float = 1.0) -> None:
        self._log(path, self._rr.DepthImage(np.ascontiguousarray(depth), meter=meter))

    def points(self, path: str, positions: np.ndarray, colors: Any = None,
               radii: Any = None, labels: Sequence[str] | None = None) -> None:
        self._log(path, self._rr.Points3D(positions, colors=colors, radii=radii,
                                          labels=labels, show_labels=False))

    def boxes(self, path: str, centers: Any, half_sizes: Any, labels: Sequence[str] | None = None,
              colors: Any = None, quaternions: Any = None, solid: bool = False,
              static: bool = False) -> None:
        fill: Literal["solid"] | None = "solid" if solid else None
        self._log(
            path, self._rr.Boxes3D(centers=centers, half_sizes=half_sizes, labels=labels,
                                   colors=colors, quaternions=quaternions, show_labels=False,
                                   fill_mode=fill), static=static)

    def strips(self, path: str, strips: Sequence[np.ndarray], colors: Any = None,
               radii: Any = None) -> None:
        self._log(path, self._rr.LineStrips3D(strips, colors=colors, radii=radii,
                                              show_labels=False))

    def transform(self, path: str, translation: Any, quaternion: Any = None) -> None:
        """Place entity ``path`` (and its children) in its parent's frame;
        ``quaternion`` is (x, y, z, w)."""
        rotation = None if quaternion is None else self._rr.Quaternion(xyzw=list(quaternion))
        self._log(path, self._rr.Transform3D(translation=list(translation),
                                             rotation=rotation))

    def pinhole(self, path: str, focal_length: float, width: int, height: int,
                opengl: bool = True, image_plane_distance: float | None = None) -> None:
        """A camera at ``path``: images logged under it are placed in 3D. ``opengl``:
        the camera looks along -Z with +Y up (pybullet's view matrix)."""
        xyz = self._rr.ViewCoordinates.RUB if opengl else self._rr.ViewCoordinates.RDF
        self._log(path, self._rr.Pinhole(focal_length=focal_length, width=width,
                                         height=height, camera_xyz=xyz,
                                         image_plane_distance=image_plane_distance))

    def mesh(self, path: str, vertices: np.ndarray, triangles: np.ndarray,
             color: Any = None, normals: np.ndarray | None = None) -> None:
        """A triangle mesh logged once, for the whole recording (place it with
        :meth:`transform` on its parent)."""
        self._log(path, self._rr.Mesh3D(vertex_positions=vertices,
                                        triangle_indices=triangles, vertex_normals=normals,
                                        albedo_factor=color), static=True)

    def clear(self, path: str) -> None:
        self._log(path, self._rr.Clear(recursive=True))

    def flush(self) -> None:
        """Write what is batched to the file, waiting at most ``FLUSH_SECONDS``."""
        if self.failure is not None:
            return
        stream = self.stream
        try:
            bounded(lambda: stream.flush(timeout_sec=FLUSH_SECONDS), FLUSH_SECONDS + 2.0,
                    f"flushing {self.path}")
        except Exception as exc:  # a timeout, or the writer thread has died
            self._failed(exc)

    def close(self) -> None:
        """Flush and close, each bounded; idempotent. A failed recording is left open
        (its writer is dead, closing it would block)."""
        if self._closed:
            return
        self._closed = True
        self.flush()
        if self.failure is not None:
            return
        stream = self.stream
        try:
            bounded(stream.disconnect, CLOSE_SECONDS, f"closing {self.path}")
        except Exception as exc:
            self._failed(exc)
            return
        # rerun's file sink reports a failed write only in its own log: a complete
        # recording ends with its footer (rerun 0.41's RRF2FOOT), a cut one does not.
        if not self.complete():
            self._failed(OSError(errno.EIO, "the file ends without rerun's footer"))

    def complete(self) -> bool:
        """Whether the file ends with an ``.rrd`` footer (a closed, whole recording)."""
        try:
            with open(self.path, "rb") as fh:
                fh.seek(max(0, self.path.stat().st_size - 64))
                return FOOTER in fh.read()[-16:]
        except OSError:
            return False


class _Discard:
    """Stands in for a failed stream: every call does nothing."""

    def __getattr__(self, name: str) -> Callable[..., None]:
        return lambda *args, **kwargs: None


# ------------------------------------------------------------------ viewer layouts


def executive_views() -> dict[str, Any]:
    """The panels every recording has, by role: ``tree`` (snapshot and blackboard as
    tabs), ``events`` (the event log), ``metrics`` (time series)."""
    import rerun.blueprint as rrb

    return {
        "tree": rrb.Tabs(
            rrb.TextDocumentView(origin="bt/tree", name="tree"),
            rrb.TextDocumentView(origin="bt/blackboard", name="blackboard"),
            rrb.TextDocumentView(origin="summary", name="summary"),
            name="tree",
        ),
        "events": rrb.TextLogView(
            origin="/", contents=["/bt/events", "/bt/errors", "/world/truth/**"], name="events",
            columns=rrb.TextLogColumns(
                timeline_columns=[rrb.encodings.TimelineColumn("tick", visible=False),
                                  rrb.encodings.TimelineColumn("sim_time", visible=False)],
                text_log_columns=[rrb.encodings.TextLogColumn("loglevel"),
                                  rrb.encodings.TextLogColumn("body"),
                                  rrb.encodings.TextLogColumn("entitypath", visible=False)])),
        "metrics": rrb.TimeSeriesView(origin="metrics", name="metrics"),
    }


def default_blueprint() -> Any:
    """The layout of a world that offers none: tree and metrics, events below."""
    import rerun.blueprint as rrb

    views = executive_views()
    return rrb.Blueprint(
        rrb.Vertical(rrb.Horizontal(views["tree"], views["metrics"], column_shares=[1, 1]),
                     views["events"], row_shares=[2, 1]),
        rrb.TimePanel(state="collapsed", play_state="following"), rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"), auto_views=False)
