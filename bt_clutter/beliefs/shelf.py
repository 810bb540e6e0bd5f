"""What the robot believes about the shelf: object boxes and a free/occupied/hidden voxel grid.

Perception (:mod:`bt_clutter.perception.shelf`) builds a :class:`ShelfBelief`
from each camera frame; the shelf planner (:mod:`bt_clutter.planners.shelf`)
and the shelf primitives read it. Nothing in it comes from the simulator's
ground truth.

The voxel grid covers the *planning bounding box* (thesis 3.4.1 c: the
extent of the support plane) from the support up to a little above the
target's height, which is all the search needs: the target stands on the
support, and every object does too, so an object's lower part tells where it
stands. Each voxel is

* ``FREE`` — seen empty at some time and not inside an object box now
  (knowledge is kept across moves: a voxel seen free behind an object that
  was moved stays free, Fig. 3.10l);
* ``OCCUPIED`` — inside a perceived object box;
* ``HIDDEN`` — never seen: what could hold the target.

    >>> grid = VoxelGrid.from_bounds((0, 0, 0), (0.1, 0.05, 0.02), 0.01)
    >>> grid.shape, grid.count
    ((10, 5, 2), 100)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

FREE = 0
OCCUPIED = 1
HIDDEN = 2
STATE_NAMES = ("free", "occupied", "hidden")
# The search target's id in every belief that sees it (perceived objects are 0, 1, ...).
TARGET_ID = -1
# What a tree writes for the target in a target reference: ``target: {object: target}``.
TARGET_WORD = "target"


@dataclass(frozen=True)
class VoxelGrid:
    """An axis-aligned grid of cubic voxels; flat index ``(i * ny + j) * nz + k``."""

    origin: tuple[float, float, float]  # low corner
    size: float  # edge length, metres
    shape: tuple[int, int, int]

    @classmethod
    def from_bounds(cls, lo: tuple[float, float, float] | np.ndarray,
                    hi: tuple[float, float, float] | np.ndarray, size: float) -> VoxelGrid:
        """The grid of ``size`` voxels covering ``lo..hi`` (rounded to whole voxels)."""
        lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        if size <= 0 or np.any(hi_a <= lo_a):
            raise ValueError(f"empty voxel grid {lo_a}..{hi_a} at size {size}")
        shape = tuple(int(v) for v in np.maximum(1, np.round((hi_a - lo_a) / size)))
        return cls(tuple(float(v) for v in lo_a), float(size), shape)  # type: ignore[arg-type]

    @property
    def count(self) -> int:
        return int(np.prod(self.shape))

    @property
    def lo(self) -> np.ndarray:
        return np.asarray(self.origin, dtype=float)

    @property
    def hi(self) -> np.ndarray:
        result: np.ndarray = self.lo + self.size * np.asarray(self.shape, dtype=float)
        return result

    def centers(self) -> np.ndarray:
        """(count, 3) voxel centres in flat-index order."""
        axes = [self.origin[a] + (np.arange(self.shape[a]) + 0.5) * self.size for a in range(3)]
        gx, gy, gz = np.meshgrid(*axes, indexing="ij")
        return np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)

    def index(self, points: np.ndarray) -> np.ndarray:
        """Flat index of the voxel holding each point (..., 3); -1 outside the grid."""
        ijk = np.floor((np.asarray(points, dtype=float) - self.lo) / self.size).astype(np.int64)
        shape = np.asarray(self.shape)
        inside = np.all((ijk >= 0) & (ijk < shape), axis=-1)
        flat = (ijk[..., 0] * shape[1] + ijk[..., 1]) * shape[2] + ijk[..., 2]
        return np.where(inside, flat, -1)

    def in_boxes(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(count,) bool: voxels any part of which lies inside one of the boxes
        ``lo[i]..hi[i]`` (n, 3): what an object there may fill."""
        out = np.zeros(self.shape, dtype=bool)
        lo = np.asarray(lo, dtype=float).reshape(-1, 3)
        hi = np.asarray(hi, dtype=float).reshape(-1, 3)
        shape = np.asarray(self.shape)
        for a, b in zip(lo, hi, strict=True):
            i0 = np.clip(np.floor((a - self.lo) / self.size + 1e-9), 0, shape).astype(int)
            i1 = np.clip(np.ceil((b - self.lo) / self.size - 1e-9), 0, shape).astype(int)
            if np.all(i1 > i0):
                out[i0[0]:i1[0], i0[1]:i1[1], i0[2]:i1[2]] = True
        return out.ravel()


@dataclass(frozen=True)
class VoxelBelief:
    """Free / occupied / hidden state of every voxel (see the module docstring)."""

    grid: VoxelGrid
    seen_free: np.ndarray  # (count,) bool: ever observed empty (kept across moves)
    occupied: np.ndarray  # (count,) bool: inside a perceived object box now

    @property
    def state(self) -> np.ndarray:
        """(count,) uint8 of FREE / OCCUPIED / HIDDEN."""
        s = np.full(self.grid.count, HIDDEN, dtype=np.uint8)
        s[self.seen_free] = FREE
        s[self.occupied] = OCCUPIED
        return s

    @property
    def free(self) -> np.ndarray:
        result: np.ndarray = self.seen_free & ~self.occupied
        return result

    @property
    def hidden(self) -> np.ndarray:
        result: np.ndarray = ~self.seen_free & ~self.occupied
        return result

    def counts(self) -> dict[str, int]:
        st = self.state
        return {name: int(np.count_nonzero(st == i)) for i, name in enumerate(STATE_NAMES)}


@dataclass(frozen=True)
class ObjectBox:
    """One perceived object: an axis-aligned box around its cluster (thesis 3.4.1 d).

    ``lo``/``hi`` are the planning box: the cluster's bounds, given extra depth
    when the measured depth is small (``deepened``) and extended down to the
    support when the cluster does not touch it (``occluded``: something in
    front hides its lower part). ``measured_lo``/``measured_hi`` are the
    cluster's own bounds.
    """

    id: int
    lo: np.ndarray  # (3,)
    hi: np.ndarray  # (3,)
    measured_lo: np.ndarray
    measured_hi: np.ndarray
    color: np.ndarray  # (3,) mean RGB in [0, 1]
    points: int  # cluster size (downsampled)
    occluded: bool = False
    deepened: bool = False
    is_target: bool = False

    @property
    def center(self) -> np.ndarray:
        result: np.ndarray = (self.lo + self.hi) / 2.0
        return result

    @property
    def half(self) -> np.ndarray:
        result: np.ndarray = (self.hi - self.lo) / 2.0
        return result

    @property
    def width(self) -> float:
        """Extent along Y: what a front grasp closes on."""
        return float(self.hi[1] - self.lo[1])

    @property
    def height(self) -> float:
        return float(self.hi[2] - self.lo[2])

    def moved_to(self, x: float, y: float) -> ObjectBox:
        """The same box with its footprint centre at ``(x, y)``."""
        d = np.array([x, y, 0.0]) - np.array([*self.center[:2], 0.0])
        return ObjectBox(self.id, self.lo + d, self.hi + d, self.measured_lo + d,
                         self.measured_hi + d, self.color, self.points, self.occluded,
                         self.deepened, self.is_target)


@dataclass(frozen=True)
class Move:
    """Move one perceived object: its box before and after, and how (pick or push)."""

    object: int  # id in the belief the plan was made on
    kind: str  # "pick" (front pick-and-place) | "push" (sideways)
    source_lo: tuple[float, float, float]
    source_hi: tuple[float, float, float]
    dest_lo: tuple[float, float, float]
    dest_hi: tuple[float, float, float]
    # How the planner means it made (geometry.shelf_moves.move_path, which the primitive
    # checks the move with too): the hand ("front" level, "front_pitched"; "" undecided)
    # and, for a remove, the tray slot (-1: the primitive picks).
    approach: str = ""
    tray_slot: int = -1

    @property
    def displacement(self) -> np.ndarray:
        result: np.ndarray = (np.asarray(self.dest_lo) + np.asarray(self.dest_hi)
                              - np.asarray(self.source_lo) - np.asarray(self.source_hi)) / 2.0
        return result

    def as_dict(self) -> dict[str, Any]:
        """Plain data for the blackboard and recordings."""
        out: dict[str, Any] = {"object": self.object, "kind": self.kind,
                               "source": [list(self.source_lo), list(self.source_hi)],
                               "destination": [list(self.dest_lo), list(self.dest_hi)]}
        if self.approach:
            out["approach"] = self.approach
        if self.tray_slot >= 0:
            out["tray_slot"] = self.tray_slot
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Move:
        (slo, shi), (dlo, dhi) = d["source"], d["destination"]
        return cls(int(d["object"]), str(d["kind"]), tuple(slo), tuple(shi), tuple(dlo),
                   tuple(dhi), str(d.get("approach", "")), int(d.get("tray_slot", -1)))


@dataclass
class ShelfBelief:
    """Everything perception tells the shelf search (one per observation)."""

    stamp: float
    plane: np.ndarray  # (4,) support plane a, b, c, d (normal up)
    support_z: float
    box_lo: np.ndarray  # (3,) planning bounding box (support extent, up to the grid's top)
    box_hi: np.ndarray
    camera_eye: np.ndarray  # (3,) camera position in the world (from the frame's view matrix)
    # The objects that are not the target: what the search planner may move out of its way.
    objects: list[ObjectBox] = field(default_factory=list)
    # The target when perception sees it: a box like the others, id TARGET_ID, is_target.
    target: ObjectBox | None = None
    voxels: VoxelBelief | None = None
    cloud: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # downsampled object cloud
    cloud_colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    support_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    timings_ms: dict[str, float] = field(default_factory=dict)
    # The target is where an earlier frame saw it, this frame showing nothing there
    # (neither the target nor empty space): see perception.shelf's ``remember_target``.
    target_remembered: bool = False
    # The target's box was measured from the colour image alone (no depth on it: the
    # projector's shadow; perception.shelf_shadow): its place is known to a few cm.
    target_colour_only: bool = False

    @property
    def target_visible(self) -> bool:
        return self.target is not None

    @property
    def perceived(self) -> list[ObjectBox]:
        """Every perceived box: the objects, then the target when seen (what a hand may hit)."""
        return [*self.objects, *([self.target] if self.target is not None else [])]

    def log_to(self, recorder: Any, max_free: int = 4000) -> None:
        """Fig. 3.10's perception panels: the cloud and the support, the planning box, the
        object boxes (and the target's, once seen) and the voxel belief by state."""
        if len(self.cloud):
            recorder.points("world/belief/cloud", self.cloud,
                            colors=(np.clip(self.cloud_colors, 0, 1) * 255).astype(np.uint8),
                            radii=0.002)
        if len(self.support_points):
            recorder.points("world/belief/support", self.support_points,
                            colors=np.full((len(self.support_points), 3), 235, dtype=np.uint8),
                            radii=0.0015)
        recorder.boxes("world/belief/planning_box", [(self.box_lo + self.box_hi) / 2.0],
                       [(self.box_hi - self.box_lo) / 2.0], labels=["planning box"],
                       colors=np.array([[230, 120, 200]], dtype=np.uint8))
        if self.objects:
            labels = [f"object {o.id}" + (" occluded" if o.occluded else "")
                      + (" deepened" if o.deepened else "") for o in self.objects]
            recorder.boxes("world/belief/objects", [o.center for o in self.objects],
                           [o.half for o in self.objects], labels=labels,
                           colors=(np.array([o.color for o in self.objects]) * 255).astype(np.uint8))
        else:
            recorder.clear("world/belief/objects")
        if self.target is not None:
            recorder.boxes("world/belief/target", [self.target.center], [self.target.half],
                           labels=["TARGET"], colors=np.array([[255, 40, 40]], dtype=np.uint8))
        else:
            recorder.clear("world/belief/target")
        if self.voxels is None:
            return
        centres = self.voxels.grid.centers()
        state = self.voxels.state
        colors = {FREE: (60, 200, 80), OCCUPIED: (220, 60, 60), HIDDEN: (120, 120, 130)}
        for value, name in enumerate(STATE_NAMES):
            idx = np.flatnonzero(state == value)
            if value != OCCUPIED and len(idx) > max_free:  # free and hidden, subsampled
                idx = idx[np.linspace(0, len(idx) - 1, max_free).astype(int)]
            if len(idx):
                recorder.points(f"world/belief/voxels/{name}", centres[idx],
                                colors=np.array([colors[value]] * len(idx), dtype=np.uint8),
                                radii=0.003 if value != FREE else 0.0015)
            else:
                recorder.clear(f"world/belief/voxels/{name}")

    def object(self, object_id: int) -> ObjectBox:
        """The perceived box ``object_id``; :data:`TARGET_ID` is the target, when seen."""
        for o in self.perceived:
            if o.id == object_id:
                return o
        if object_id == TARGET_ID:
            raise KeyError("the target is not seen")
        raise KeyError(f"no object {object_id} in the belief")
