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
``metrics/<group>/<name>``  task metrics over time, by scale (:func:`metric_group`)
========================  ==================================================

Metrics are logged as ``metrics/<name>`` and filed under ``metrics/<group>/<name>``
by :func:`metric_group` (counts, times, gains, samples), so each panel of the
viewer holds values of one scale: 16,000 target samples would flatten every
count of the same plot at 0.

A recorder writes to a file, and/or streams to a viewer (:class:`Sinks`: a
spawned native viewer, a gRPC server with the web viewer, a running viewer).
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
from dataclasses import dataclass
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
METRIC_GROUPS = ("counts", "times", "gains", "samples")


def metric_group(name: str) -> str:
    """The panel a metric belongs to, by its name: ``times`` (``*_ms``, ``*_s``, seconds,
    time), ``gains`` (gains, entropies, probabilities ``p_*``, costs), ``samples`` (large
    counts: samples, pixels, densities), else ``counts``.

    >>> " ".join(metric_group(n) for n in ("pushes", "planning_ms_h1", "plan_gain",
    ...                                     "target_samples"))
    'counts times gains samples'
    """
    words = name.lower().split("_")
    if words[-1] in ("ms", "s") or "ms" in words or {"seconds", "time", "latency"} & set(words):
        return "times"
    if {"gain", "entropy", "cost"} & set(words) or words[0] == "p":
        return "gains"
    if {"samples", "pixels", "density"} & set(words):
        return "samples"
    return "counts"


def metric_path(path: str) -> str:
    """``metrics/<name>`` -> ``metrics/<group>/<name>``; other paths unchanged."""
    head, _, name = path.partition("/")
    if head != "metrics" or not name or "/" in name:
        return path
    return f"metrics/{metric_group(name)}/{name}"


@dataclass(frozen=True)
class Sinks:
    """Where a recording goes besides its file: ``view`` spawns a native viewer,
    ``serve_web`` serves it over gRPC on ``grpc_port`` and hosts the web viewer on
    ``serve_web`` (a port; 0: any free one), ``connect`` streams to a running viewer
    (``rerun+http://HOST:PORT/proxy``, or a port of this machine)."""

    view: bool = False
    serve_web: int | None = None
    grpc_port: int = 9876
    connect: str | None = None
    bind: str = "127.0.0.1"
    executable: str | None = None  # the rerun viewer --view spawns (default: "rerun")

    @property
    def live(self) -> bool:
        return self.view or self.serve_web is not None or self.connect is not None

    @property
    def view_port(self) -> int:
        """The port of the native viewer ``view`` spawns (beside a served run's)."""
        return self.grpc_port + 1 if self.serve_web is not None else 9876

    def grpc_url(self, host: str | None = None) -> str:
        return f"rerun+http://{host or self._host}:{self.grpc_port}/proxy"

    def web_url(self) -> str:
        """The web viewer's address, already pointed at the served run."""
        from urllib.parse import quote

        return f"http://{self._host}:{self.serve_web}/?url={quote(self.grpc_url(), safe='')}"

    @property
    def _host(self) -> str:
        return "127.0.0.1" if self.bind in ("0.0.0.0", "::") else self.bind


def connect_url(address: str) -> str:
    """A viewer address as rerun wants it: ``PORT`` or ``HOST:PORT`` become
    ``rerun+http://HOST:PORT/proxy``."""
    if "://" in address:
        return address
    host, _, port = address.rpartition(":")
    return f"rerun+http://{host or '127.0.0.1'}:{port}/proxy"


# Streams whose writer died (see Recorder._failed): never dropped.
_FAILED_STREAMS: list[Any] = []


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
    def arrows(self, path: str, origins: Any, vectors: Any, labels: Sequence[str] | None = None,
               colors: Any = None, radii: Any = None) -> None: ...
    def clear(self, path: str) -> None: ...
    def flush(self) -> None: ...
    def close(self) -> None: ...


class Recorder(NullRecorder):
    """Records to ``path`` (an ``.rrd`` file) through its own RecordingStream, and/or
    streams live to the viewers ``sinks`` names (``path`` may then be None)."""

    enabled = True
    path: Path | None

    def __init__(self, path: str | Path | None, application_id: str = "bt-clutter",
                 blueprint: Any = None, flush_interval: float = 2.0,
                 sinks: Sinks | None = None) -> None:
        import rerun as rr

        self._rr = rr
        self.path = Path(path) if path is not None else None
        sinks = sinks or Sinks()
        # Batches of up to ``flush_interval`` seconds: a killed run loses at most that
        # much, and the file holds few, large chunks (the viewer loads it faster than
        # rerun's default 200 ms batches). A live viewer gets smaller batches.
        tick = min(flush_interval, 0.2) if sinks.live else flush_interval
        batching = rr.ChunkBatcherConfig(flush_tick=tick, flush_num_bytes=64 << 20,
                                         flush_num_rows=1 << 40)
        self.stream: Any = rr.RecordingStream(application_id, batcher_config=batching)
        self.failure: str | None = None
        self._closed = False
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        stream = self.stream
        if not sinks.live:  # a file only: rerun's own save()
            path = str(self.path)
            self._open(lambda: stream.save(path, default_blueprint=blueprint))
            return
        targets: list[Any] = []
        if self.path is not None:
            targets.append(rr.FileSink(str(self.path)))
        if sinks.view:
            rr.spawn(port=sinks.view_port, connect=False, recording=self.stream,
                     executable_path=sinks.executable)
            targets.append(rr.GrpcSink(connect_url(str(sinks.view_port))))
        if sinks.connect is not None:
            targets.append(rr.GrpcSink(connect_url(sinks.connect)))
        if sinks.serve_web is not None:
            targets.append(rr.GrpcServerSink(bind_ip=sinks.bind, port=sinks.grpc_port))
        if not self._open(lambda: stream.set_sinks(*targets, default_blueprint=blueprint)):
            return
        if sinks.serve_web is not None:
            rr.serve_web_viewer(web_port=sinks.serve_web, open_browser=False,
                                connect_to=sinks.grpc_url())

    def _open(self, start: Callable[[], Any]) -> bool:
        """Start the stream's sinks within ``CLOSE_SECONDS``: on a full disk rerun's save()
        and set_sinks() can block without end. A failure ends the recording, not the run
        (which then ends with status error)."""
        try:
            bounded(start, CLOSE_SECONDS, f"opening {self.path or 'the live stream'}")
        except Exception as exc:
            self._failed(exc)
            return False
        return True

    def _failed(self, exc: BaseException) -> None:
        """Keep the first failure; from now on every call does nothing. The failed
        stream is kept (never closed: its close would block on the dead writer)."""
        if self.failure is None:
            self.failure = (
                f"--record {self.path}: {self._cause(exc)}; the file keeps what was written "
                "before (recover it with `rerun rrd optimize`)" if self.path is not None
                else f"the live recording stream: {self._cause(exc)}")
            # Kept alive for the life of the process: rerun's stream blocks in __del__ on
            # its dead writer, so a failed stream must never be garbage-collected (the CLI
            # ends with exit_now; a library caller that goes on must not hang in a GC).
            _FAILED_STREAMS.append(self.stream)
            self.stream = _Discard()
            # rerun's exit hook, or dropping the stream, would wait on the dead writer
            abandon(f"the recording stream of {self.path}")

    def _cause(self, exc: BaseException) -> str:
        try:
            full = self.path is not None and shutil.disk_usage(self.path.parent).free == 0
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
        self._log(metric_path(path),
                  self._rr.Scalars(np.atleast_1d(np.asarray(value, dtype=float))))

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

    def arrows(self, path: str, origins: Any, vectors: Any, labels: Sequence[str] | None = None,
               colors: Any = None, radii: Any = None) -> None:
        """Arrows from ``origins`` along ``vectors`` (both N x 3), e.g. a planned move."""
        self._log(path, self._rr.Arrows3D(origins=origins, vectors=vectors, labels=labels,
                                          colors=colors, radii=radii, show_labels=True))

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
        """Whether the file ends with an ``.rrd`` footer (a closed, whole recording);
        True without a file (a live stream only)."""
        if self.path is None:
            return True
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


def metric_views(groups: Sequence[str] = METRIC_GROUPS) -> Any:
    """The metrics as tabs of time series, one per group of similar scale."""
    import rerun.blueprint as rrb

    names = {"counts": "counts", "times": "times (ms, s)", "gains": "gains, entropy, P",
             "samples": "samples, pixels"}
    return rrb.Tabs(*[rrb.TimeSeriesView(origin=f"metrics/{g}", name=f"metrics: {names[g]}")
                      for g in groups], name="metrics")


def executive_views(metric_groups: Sequence[str] = METRIC_GROUPS,
                    plan_log: bool = False) -> dict[str, Any]:
    """The panels every recording has, by role: ``tree`` (snapshot, blackboard, the
    running primitive's plan and the summary as tabs), ``events`` (the event log; with ``plan_log`` a tab of the planner's text
    beside it), ``metrics`` (time series by group, :func:`metric_views`)."""
    import rerun.blueprint as rrb

    events: Any = rrb.TextLogView(
        origin="/", contents=["/bt/events", "/bt/errors", "/world/truth/**"], name="events",
        columns=rrb.TextLogColumns(
            timeline_columns=[rrb.encodings.TimelineColumn("tick", visible=False),
                              rrb.encodings.TimelineColumn("sim_time", visible=False)],
            text_log_columns=[rrb.encodings.TextLogColumn("loglevel"),
                              rrb.encodings.TextLogColumn("body"),
                              rrb.encodings.TextLogColumn("entitypath", visible=False)]))
    if plan_log:
        events = rrb.Tabs(events, rrb.TextLogView(
            origin="/", contents=["/world/plan/text", "/world/belief/text",
                                  "/world/belief/inference"],
            name="plan and belief (text)"), name="events")
    return {
        "tree": rrb.Tabs(
            rrb.TextDocumentView(origin="bt/tree", name="tree"),
            rrb.TextDocumentView(origin="bt/blackboard", name="blackboard"),
            rrb.TextDocumentView(origin="world/primitive/plan", name="primitive"),
            rrb.TextDocumentView(origin="summary", name="summary"),
            name="tree",
        ),
        "events": events,
        "metrics": metric_views(metric_groups),
    }


def panels() -> list[Any]:
    """The viewer's side panels as the layouts leave them: collapsed, playing along."""
    import rerun.blueprint as rrb

    return [rrb.TimePanel(state="collapsed", play_state="following"),
            rrb.SelectionPanel(state="collapsed"), rrb.BlueprintPanel(state="collapsed")]


def default_blueprint() -> Any:
    """The layout of a world that offers none: tree and metrics, events below."""
    import rerun.blueprint as rrb

    views = executive_views()
    return rrb.Blueprint(
        rrb.Vertical(rrb.Horizontal(views["tree"], views["metrics"], column_shares=[1, 1]),
                     views["events"], row_shares=[2, 1]),
        *panels(), auto_views=False)
