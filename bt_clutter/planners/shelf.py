"""Interactive object search on a shelf (thesis 3.4.1 planning b-f, Algorithm 1), pure.

One planning step on a :class:`~bt_clutter.beliefs.shelf.ShelfBelief`:

1. **target-pose samples** (planning c): ``k_t`` poses of the target (upright, on the
   support, turned about the vertical), each a lattice of ~100 points of the
   target's known size, none of them in known-free space (beyond the thesis, with
   ``seen_free_stays_free``: nor in space seen free before a box was put there; the
   thesis' free state is the last resort of :func:`plan_step`);
2. **movable objects** (planning b): not partly hidden by another object's box,
   with a clear path for the hand's front grasp (fingers, hand housing and
   wrist footprints, :data:`~bt_clutter.domain.shelf.FRONT_HAND`);
3. **moves** (planning d): ``k_v`` destinations per object — anywhere free for an
   object the gripper can hold (``pick``), sideways into neighbouring free
   space for one too wide to grasp (``push``) — whose footprint, the path of the
   carried object and the hand's footprints collide with no other object nor
   the shelf's walls, within the hand's reach (``reach``: the robot's own
   :class:`~bt_clutter.geometry.shelf.FrontReach`, from its IK among the
   shelf's boards, for the grasp or push pose at the source and at the
   destination; without one, reach is not limited). Beyond the thesis:
   a destination may not hide, or stand in the hand's path to, another object
   that can be moved now (``keep_others_movable``: a one-step plan cannot see
   that it walls the search in), a place not even for an object hidden or
   blocked now (``keep_hidden_movable``: the free strip in front of a full front
   row is the second row's grasp path), and a place keeps
   ``object_clearance`` from other boxes (closer, perception merges the two); a push
   never strands its object against a side wall, where the hand no longer fits to push
   it back (``keep_pushes_reversible``; :func:`plan_step` keeps such pushes as the
   last resort); pushes take the level hand where it reaches, else the pitched one
   (the primitive's choice); and while the holding
   tray has free slots (``tray_slots``, 0 by default: the thesis' move set), a
   graspable object may also be taken off the shelf (``remove``): it reveals all
   its object hid and hides nothing, and is listed first, so of equal gains the
   planner removes rather than places; with the tray full, an object on it
   (``tray_items``, the robot's record) may be put back onto a free shelf pose
   (``replace``, sampled like a pick): it reveals nothing, but frees the slot a
   remove needs as the second move of a plan;
4. **gain** (planning e): the fraction of the target samples a move sequence
   reveals, simulated on the belief: a sample is revealed when at least
   ``min_visible`` of its points are in the camera's line of sight once the
   moved objects' boxes stand at their destinations;
5. **search** (planning f): the sequence of at most ``horizon`` moves with the
   most gain, never moving one object twice in a row (each object moves at most
   once per plan, at most ``tray_slots`` removes). In the tree (:func:`plan_step`), an adaptive plan revealing
   less than ``min_gain`` of the samples below the longest horizon raises the
   horizon instead, like a plan without gain in Algorithm 1; and a step that
   would end the search (no gain) plans once more with the thesis' own
   destination rules (``thesis_last_resort``, :func:`thesis_rules`).

Simulating moves is fast because lines of sight are computed once per voxel:
every sample point is taken at its voxel's centre, and each such voxel gets the
bit set of the object boxes between it and the camera (its *occluder mask*) and,
per candidate destination, whether the box placed there would hide it. Moving
the objects ``X`` reveals a point exactly when its mask is a subset of ``X`` and
no placed box hides it, so counting revealed points is sparse-matrix algebra.

The search is **exact** over the sampled moves. Horizon 1 evaluates every move.
Horizon 2 is a branch and bound: an upper bound per first move (its own gain plus
everything the second object could reveal if its destination hid nothing) orders
the first moves, each is expanded exactly over all second moves, and the search
stops when no remaining bound beats the best sequence found — so no sequence that
could be better is skipped. :func:`search_exhaustive` evaluates every sequence
one by one (the reference the tests compare with, and the path for horizons >= 3).

    problem = SearchProblem.build(belief, SearchParams(k_t=20_000, k_v=50), seed=0)
    plan = problem.best_plan(horizon=1)       # ShelfPlan: moves, gain, ...
    plan_step("adaptive", belief, horizon, params, rng)   # what the tree's node calls
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy import sparse

from bt_clutter.beliefs.shelf import Move, ObjectBox, ShelfBelief, VoxelBelief
from bt_clutter.domain.shelf import (
    FRONT_HAND,
    PITCHED_HAND,
    SHELF,
    TARGET,
    TRAY,
    FrontHand,
    ShelfLayout,
    TrayLayout,
)
from bt_clutter.geometry.shelf import (
    OUTSIDE,
    FreeMap,
    FrontReach,
    box_rects,
    grasp_rects,
    grasp_x,
    occluder_masks,
    push_front,
    push_pose,
    rects_overlap,
    segments_hit_boxes,
    wall_rects,
)

PLANNERS: tuple[str, ...] = ("adaptive", "greedy", "random")
NOT_HERE = "target not here"
NO_MOVES = "no valid moves"
NO_GAIN = "no information gain"
REMOVE = "remove"  # a move's kind: off the shelf to the holding tray
REPLACE = "replace"  # a move's kind: from the holding tray back onto a free shelf pose
# Blocker bit of the shelf's walls (object bits are 0..60): a move blocked by a wall is
# never valid, whatever is moved first.
WALL = np.int64(1) << np.int64(62)


@dataclass(frozen=True)
class TrayItem:
    """An object the robot put on the holding tray (its own record: the camera does not
    see the tray): the slot it stands on and its size (depth, width, height above the
    support)."""

    slot: int
    size: tuple[float, float, float]


@dataclass(frozen=True)
class SearchParams:
    """The planner's knobs (defaults: the thesis' k_t = 20,000 and k_v = 50)."""

    k_t: int = 20_000  # target-pose samples
    k_v: int = 50  # destinations per object
    target_size: tuple[float, float, float] = TARGET.size
    target_points: tuple[int, int, int] = (4, 4, 6)  # lattice per sample: 96 points
    min_visible: int = 5  # points of a sample in view for it to count as revealed
    # An adaptive plan revealing less than this fraction of the samples (slivers along the
    # edges of shadows) below the longest horizon raises the horizon instead.
    min_gain: float = 0.10
    clearance: float = 0.006  # kept between a destination and anything else, m
    # Kept between a place (pick) and another object's box (beyond the thesis): closer, the
    # two clusters merge in perception (cluster and fragment gaps 1.2-2 cm, 3 cm to
    # attach stragglers) and the planner sees one wide object it can only push. (A push
    # keeps ``clearance``: it slides an object along its row, where room is short.)
    object_clearance: float = 0.025
    min_displacement: float = 0.04  # shortest move worth making, m
    min_push: float = 0.04
    max_push: float = 0.15  # "neighbouring free space" of a push, m
    min_push_height: float = 0.13  # shorter objects cannot be pushed by the edge-on hand, m
    # Never put an object where it hides, or blocks the hand's path to, another object
    # that can be moved now (a one-step plan cannot see that it walls a search in).
    keep_others_movable: bool = True
    # ... nor (picks) one that is hidden or blocked now: once uncovered it would be walled
    # in (beyond the thesis; the free strip in front of a full front row is every second-row
    # object's grasp path). False: only the objects movable now.
    keep_hidden_movable: bool = True
    # Never push a push-only object where the turned hand no longer fits (or reaches) on its
    # far side, against a side wall: it could never be pushed back out of that column and
    # walls in what stands behind it, also what is not seen yet (beyond the thesis).
    # plan_step keeps such pushes as the last resort. False: any push.
    keep_pushes_reversible: bool = True
    # Before a search gives up (no plan with any gain at the longest horizon, or nothing to
    # move), plan_step plans once more with the thesis' own rules for destinations: the
    # rules above beyond the thesis (keep_others_movable, keep_hidden_movable,
    # keep_pushes_reversible, object_clearance) are preferences, and any move that
    # reveals something beats stopping. False: stop.
    thesis_last_resort: bool = True
    # A target pose never overlaps space seen free, also where a box stands now: the
    # target does not move, so space it was seen not to fill stays without it (beyond the
    # thesis' free state, which counts a box's footprint as free only once it leaves).
    # Otherwise a box put into known-free space makes its own footprint look hidden, and
    # moving it away again looks like a reveal: pushed back and forth, it reveals nothing.
    # False: only voxels free now.
    seen_free_stays_free: bool = True
    # Where the robot's front hand reaches (its IK among the shelf's boards, a priori):
    # moves whose grasp or push poses lie beyond are never proposed. None: no limit.
    reach: FrontReach | None = None
    layout: ShelfLayout = SHELF  # where the hand enters the shelf, its walls
    face_margin: float = 0.01  # inset of the face points tested for partial occlusion
    sample_batches: int = 30  # rejection-sampling rounds of 2 k_t candidates each
    candidates_per_destination: int = 30
    hand: FrontHand = FRONT_HAND  # the level hand, used wherever it reaches
    pitched_hand: FrontHand = PITCHED_HAND  # deeper, pitched down (needs ``reach``)
    # Free slots of the holding tray (beyond the thesis' pick / push): a graspable movable
    # object may also be taken off the shelf (``remove``), revealing what it hid without
    # walling anything in; at most this many removes per plan. 0: the thesis' move set.
    tray_slots: int = 0
    # What stands on the tray. With the tray full, each may be put back onto a free shelf
    # pose (``replace``, placed like a pick): worth nothing alone, it frees the slot the
    # next move's remove needs (a plan of two moves). A replace hides what its box hides,
    # so the pair's gain counts the space it covers again.
    tray_items: tuple[TrayItem, ...] = ()
    # Widest perceived box the gripper is planned to close on (None: the hand's
    # ``max_grasp_width``, its opening less ``open_margin``). Boxes stand turned by up to
    # 0.15 rad, which widens a 6.5 cm juice box's bounding box to 7.2 cm.
    max_grasp_width: float | None = None
    # Moves the robot refused or failed this search (its own record: unreachable, collision,
    # blocked), beyond the thesis: a move of the same object, of the same kind, to within
    # ``refused_radius`` of one of them is not proposed again (the same IK would refuse it).
    refused: tuple[Move, ...] = ()
    refused_radius: float = 0.05
    # A refused move belongs to the object now standing where its source stood: boxes are
    # re-perceived every observation, so a refused object never stands exactly there. Its
    # centre within this of the source's, or, as wide as the source (within
    # ``refused_source_width``), its footprint covering at least ``refused_source_overlap``
    # of the smaller of the two footprints: a box given more depth once more of it is seen
    # moves its centre by centimetres, but not its width; a neighbour's box does not
    # overlap the source, and a box perception merged with a neighbour is wider. Of several
    # such objects, the one overlapping most.
    refused_source_radius: float = 0.04
    refused_source_overlap: float = 0.5
    refused_source_width: float = 0.02
    tray: TrayLayout = TRAY

    def __post_init__(self) -> None:
        if self.k_t < 1 or self.k_v < 1:
            raise ValueError("k_t and k_v must be at least 1")
        if self.min_visible < 1:
            raise ValueError("min_visible must be at least 1")
        if self.tray_slots < 0:
            raise ValueError("tray_slots must not be negative")


@dataclass(frozen=True)
class ShelfPlan:
    """A planned move sequence and what the planner knows about it."""

    moves: tuple[Move, ...]
    gain: float  # fraction of the target samples the sequence reveals
    revealed: int  # how many samples
    samples: int  # valid target samples (0: the target cannot be here)
    horizon: int
    exhausted: bool = False  # no plan with gain exists (stop: see reason)
    reason: str = ""
    seconds: float = 0.0  # wall-clock planning time (experiments only)
    evaluated: int = 0  # move sequences whose gain was computed exactly
    stats: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------- samples


def footprint_overlap(lo: np.ndarray, hi: np.ndarray, other_lo: np.ndarray,
                      other_hi: np.ndarray) -> np.ndarray:
    """(n,) area of the intersection of the footprints of the boxes ``lo..hi`` (n, 3) and
    of the box ``other_lo..other_hi``, as a fraction of the smaller of each pair."""
    dx = np.minimum(hi[:, 0], other_hi[0]) - np.maximum(lo[:, 0], other_lo[0])
    dy = np.minimum(hi[:, 1], other_hi[1]) - np.maximum(lo[:, 1], other_lo[1])
    inter = np.clip(dx, 0.0, None) * np.clip(dy, 0.0, None)
    area = (hi[:, 0] - lo[:, 0]) * (hi[:, 1] - lo[:, 1])
    other = float((other_hi[0] - other_lo[0]) * (other_hi[1] - other_lo[1]))
    return inter / np.maximum(np.minimum(area, other), 1e-12)


def target_lattice(size: Sequence[float], counts: Sequence[int], skip_bottom: float) -> np.ndarray:
    """(P, 3) points filling the target's box in its own frame, z from the support up
    (the lowest ``skip_bottom`` left out: that layer is never seen free anyway)."""
    nx, ny, nz = counts
    sx, sy, sz = size
    xs = (np.arange(nx) + 0.5) / nx * sx - sx / 2.0
    ys = (np.arange(ny) + 0.5) / ny * sy - sy / 2.0
    zs = skip_bottom + (np.arange(nz) + 0.5) / nz * (sz - skip_bottom)
    g = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1)
    return g.reshape(-1, 3)


def sample_target_poses(voxels: VoxelBelief, support_z: float, params: SearchParams,
                        rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``k_t`` valid target poses ``(x, y, yaw)`` and their points' voxel indices (k, P).

    Candidate centres are drawn uniformly over the voxel columns that are not free
    up to the target's height (a valid pose's centre must stand in one), yaw
    uniformly; a pose is valid when every point lies in the grid and none in a
    free voxel (thesis 3.4.1 planning c), nor with ``seen_free_stays_free`` in one seen
    free before a box was put there. A pose whose points all stand on such
    columns is valid at once, so only the poses near an edge of the hidden space
    have their points checked one by one.
    """
    grid = voxels.grid
    lattice = target_lattice(params.target_size, params.target_points, grid.size)
    lattice[:, 2] += support_z
    # Where the target cannot stand: space seen free, also where a box stands now.
    flat_free: np.ndarray = np.asarray(
        voxels.seen_free if params.seen_free_stays_free else voxels.free)
    free = flat_free.reshape(grid.shape)
    top = min(grid.shape[2], int(math.ceil(params.target_size[2] / grid.size)))
    column_ok = np.asarray(~free[:, :, 1:top].any(axis=2))
    cells = np.argwhere(column_ok)
    empty = (np.zeros((0, 3)), np.zeros((0, len(lattice)), dtype=np.int64))
    if len(cells) == 0:
        return empty
    # The lattice's distinct (x, y) positions: a pose whose points all stand on such
    # columns is valid at once; only the others have each point checked.
    columns_xy = np.unique(lattice[:, :2], axis=0)
    poses: list[np.ndarray] = []
    have = 0
    for _ in range(params.sample_batches):
        n = 2 * params.k_t
        pick = cells[rng.integers(len(cells), size=n)]
        xy = grid.lo[:2] + (pick + rng.random((n, 2))) * grid.size
        yaw = rng.random(n) * (math.pi / 2.0)  # the target's square section: yaw mod 90 deg
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        px = xy[:, 0:1] + c * columns_xy[None, :, 0] - s * columns_xy[None, :, 1]
        py = xy[:, 1:2] + s * columns_xy[None, :, 0] + c * columns_xy[None, :, 1]
        i = np.floor((px - grid.origin[0]) / grid.size).astype(np.int64)
        j = np.floor((py - grid.origin[1]) / grid.size).astype(np.int64)
        inside = ((i >= 0) & (i < grid.shape[0]) & (j >= 0) & (j < grid.shape[1])).all(axis=1)
        sure = np.zeros(n, dtype=bool)
        sure[inside] = column_ok[i[inside], j[inside]].all(axis=1)
        check = np.flatnonzero(inside & ~sure)
        valid = sure
        if len(check):
            idx = _lattice_voxels(grid, lattice, xy[check], yaw[check])
            ok = np.all(idx >= 0, axis=1)
            ok[ok] = ~flat_free[idx[ok]].any(axis=1)
            valid[check] = ok
        take = np.flatnonzero(valid)[: params.k_t - have]
        poses.append(np.stack([xy[take, 0], xy[take, 1], yaw[take]], axis=1))
        have += len(take)
        if have >= params.k_t:
            break
    if have == 0:
        return empty
    out = np.concatenate(poses)
    return out, _lattice_voxels(grid, lattice, out[:, :2], out[:, 2])


def _lattice_voxels(grid: Any, lattice: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(n, P) voxel index of every lattice point of the poses ``xy``, ``yaw`` (-1 outside).

    The lattice is a stack of identical layers: the (x, y) positions are turned once
    per pose and combined with each layer's height."""
    columns_xy, col_of = np.unique(lattice[:, :2], axis=0, return_inverse=True)
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px = xy[:, 0:1] + c * columns_xy[None, :, 0] - s * columns_xy[None, :, 1]
    py = xy[:, 1:2] + s * columns_xy[None, :, 0] + c * columns_xy[None, :, 1]
    nx, ny, nz = grid.shape
    i = np.floor((px - grid.origin[0]) / grid.size).astype(np.int32)
    j = np.floor((py - grid.origin[1]) / grid.size).astype(np.int32)
    column = (i * ny + j) * nz
    column[(i < 0) | (i >= nx) | (j < 0) | (j >= ny)] = -(nx * ny * nz + nz)  # stays negative
    k = np.floor((lattice[:, 2] - grid.origin[2]) / grid.size).astype(np.int32)
    if k.min() < 0 or k.max() >= nz:
        raise ValueError("the target lattice does not fit in the voxel grid's height")
    out = column[:, col_of.ravel()] + k[None, :]
    out[out < 0] = -1
    return out.astype(np.int64)


@dataclass
class _Destinations:
    """The sampled destinations of every object, flat (index d)."""

    obj: np.ndarray  # (n,) object index
    kind: list[str]
    lo: np.ndarray  # (n, 3) the object's box at the destination
    hi: np.ndarray
    rects: list[np.ndarray]  # footprints that must stay clear (besides the box itself)
    occ: np.ndarray  # (n_voxels_used, n) bool: the box there hides the voxel
    hides_face: np.ndarray  # (n, N) bool: the box there hides part of object j's front face
    blocks_access: np.ndarray  # (n, N) bool: ... or stands in object j's grasp corridor
    of_object: list[np.ndarray]  # per object (then per tray item), its destination indices
    first_ok: np.ndarray  # (n,) bool: may be the first move (a remove with the tray full may not)

    def __post_init__(self) -> None:
        self.occ_f = self.occ.astype(np.float32)  # for sparse products


class SearchProblem:
    """One planning iteration's precomputation on a belief (see the module docstring)."""

    def __init__(self, belief: ShelfBelief, params: SearchParams, rng: np.random.Generator,
                 poses: np.ndarray, sample_voxels: np.ndarray) -> None:
        t0 = time.perf_counter()
        self.belief = belief
        self.params = params
        self.rng = rng
        self.eye = np.asarray(belief.camera_eye, dtype=float)
        assert belief.voxels is not None
        self.voxels = belief.voxels
        self.objects: list[ObjectBox] = list(belief.objects)
        n = len(self.objects)
        # The tray's objects, while it is full (a replace frees a slot only then), are the
        # search's items n, n + 1, ...: their mask bits hide no voxel (the tray stands
        # outside the camera's lines of sight into the shelf) and nothing hides or blocks
        # them.
        self.tray_items: list[TrayItem] = list(params.tray_items) if params.tray_slots == 0 else []
        self.n_items = n + len(self.tray_items)
        if self.n_items > 60:
            raise ValueError(f"the planner handles at most 60 objects, got {self.n_items}")
        self.lo = np.array([o.lo for o in self.objects]).reshape(-1, 3)
        self.hi = np.array([o.hi for o in self.objects]).reshape(-1, 3)
        self.bits = np.int64(1) << np.arange(self.n_items, dtype=np.int64)
        self.timings: dict[str, float] = {}
        # Lines of sight: occluder masks of the voxels the samples use.
        count = self.voxels.grid.count
        hit = np.bincount(sample_voxels.ravel(), minlength=count) > 0 if sample_voxels.size else (
            np.zeros(count, dtype=bool))
        used = np.flatnonzero(hit)
        lookup = np.full(count, -1, dtype=np.int64)
        lookup[used] = np.arange(len(used))
        local = lookup[sample_voxels]
        self.used_voxels = used
        self.centers = self.voxels.grid.centers()[used] if len(used) else np.zeros((0, 3))
        self.mask = occluder_masks(self.eye, self.centers, self.lo, self.hi)
        sv = local.reshape(sample_voxels.shape).astype(np.int32)
        msv = self.mask[sv]
        # Samples the camera would see already are not where the target is.
        unseen = (msv == 0).sum(axis=1) < params.min_visible
        if not unseen.all():
            poses, sv, msv = poses[unseen], sv[unseen], msv[unseen]
        self.poses = poses
        self.sv = sv
        self.msv = msv
        self.k = len(self.sv)
        self._mark("occlusion", t0)
        # Movable objects: not partly hidden, hand path clear.
        t1 = time.perf_counter()
        self.face_points = [self._face(o) for o in self.objects]
        self.hidden_by = np.zeros(n, dtype=np.int64)
        for i, pts in enumerate(self.face_points):
            others = [j for j in range(n) if j != i]
            if others and len(pts):
                hits = np.asarray(
                    segments_hit_boxes(self.eye, pts, self.lo[others], self.hi[others]).any(axis=0))
                self.hidden_by[i] = int(sum(int(self.bits[j]) for j, h in
                                            zip(others, hits.tolist(), strict=True) if h))
        widest = params.hand.max_grasp_width if params.max_grasp_width is None else (
            params.max_grasp_width)
        self.graspable = np.array([o.width <= widest for o in self.objects], dtype=bool)
        self.box_rects = box_rects(self.lo, self.hi)
        self.walls = wall_rects(params.layout)
        # The hand each object is moved with: level where it reaches, else pitched; None
        # beyond the reach of both (never movable: the wall bit makes that final).
        hands = [self._hand_for(i, o) for i, o in enumerate(self.objects)]
        self.hands = [params.hand if h is None else h for h in hands]
        self.access_rects = [grasp_rects(h, params.layout.front_x, grasp_x(o, h),
                                         float(o.center[1]), o.width) if self.graspable[i] else np.zeros(
            (0, 4)) for i, (o, h) in enumerate(zip(self.objects, self.hands, strict=True))]
        self.access_blockers = np.array([self._blockers(r, i) for i, r in
                                         enumerate(self.access_rects)], dtype=np.int64)
        for i, h in enumerate(hands):
            if h is None:
                self.access_blockers[i] |= WALL
        on_tray = np.zeros(len(self.tray_items), dtype=np.int64)
        self.hidden_by = np.concatenate([self.hidden_by, on_tray])
        self.access_blockers = np.concatenate([self.access_blockers, on_tray])
        self.refusal_owners = self._refusal_owners()
        self._mark("movable", t1)
        t2 = time.perf_counter()
        self.free_map = FreeMap(self.voxels)
        self.dest = self._sample_destinations()
        self._mark("destinations", t2)
        self.timings["samples_ms"] = self.timings.get("samples_ms", 0.0)
        # Wall-clock seconds of building this problem (samples included), added to every
        # plan's time: a planning iteration is the build and the search.
        self.build_seconds = time.perf_counter() - t0

    # ------------------------------------------------------------------ construction

    @classmethod
    def build(cls, belief: ShelfBelief, params: SearchParams | None = None,
              seed: int | np.random.Generator = 0) -> SearchProblem:
        """Sample target poses on the belief and precompute everything the search needs."""
        params = params or SearchParams()
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        if belief.voxels is None:
            raise ValueError("the belief has no voxel grid (observe with pipeline: shelf first)")
        t0 = time.perf_counter()
        poses, idx = sample_target_poses(belief.voxels, belief.support_z, params, rng)
        sample_ms = (time.perf_counter() - t0) * 1000.0
        problem = cls(belief, params, rng, poses, idx)
        problem.timings["samples_ms"] = sample_ms
        problem.build_seconds = time.perf_counter() - t0
        return problem

    def _mark(self, name: str, since: float) -> None:
        self.timings[f"{name}_ms"] = (time.perf_counter() - since) * 1000.0

    def _face(self, o: ObjectBox) -> np.ndarray:
        """Points on the box's front face, inset by ``face_margin`` (tested for occlusion)."""
        m = self.params.face_margin
        ys = np.linspace(o.lo[1] + m, o.hi[1] - m, 5) if o.hi[1] - o.lo[1] > 2 * m else [o.center[1]]
        zs = np.linspace(o.lo[2] + m, o.hi[2] - m, 5) if o.hi[2] - o.lo[2] > 2 * m else [o.center[2]]
        gy, gz = np.meshgrid(ys, zs, indexing="ij")
        return np.stack([np.full(gy.size, o.lo[0] - 1e-3), gy.ravel(), gz.ravel()], axis=1)

    def _hand_for(self, i: int, o: ObjectBox) -> FrontHand | None:
        """The level hand when the robot's reach model says it reaches object ``i``'s grasp
        (graspable) or a push pose on either of its sides, else the pitched hand when that
        does, else None. Without a reach model: the level hand."""
        p = self.params
        if p.reach is None:
            return p.hand
        for hand in (p.hand, p.pitched_hand):
            if self.graspable[i]:
                if p.reach.reachable("grasp", grasp_x(o, hand), float(o.center[1]),
                                     hand.approach)[0]:
                    return hand
                continue
            poses = [push_pose(o.lo, o.hi, sign, hand, support_z=self.belief.support_z)
                     for sign in (1.0, -1.0)]
            if any(p.reach.reachable("push", q.x_tip, q.y_start, hand.approach)[0] for q in poses):
                return hand
        return None

    def _corridor_free(self, xg: np.ndarray, y: np.ndarray, hand: FrontHand) -> np.ndarray:
        """(n,) bool: the hand's housing and wrist footprints reaching to grasps at
        ``(xg, y)`` (the part inside the shelf) lie in known-free columns."""
        x0 = float(self.voxels.grid.lo[0])
        out = np.ones(len(xg), dtype=bool)
        for half, behind in ((hand.palm_half_width, hand.palm_behind),
                             (hand.wrist_half_width, hand.wrist_behind)):
            x1 = xg - behind
            rects = np.stack([np.full(len(xg), x0), y - half, x1, y + half], axis=1)
            inside = x1 > x0 + 1e-9
            out &= ~inside | self.free_map.free(rects)
        return out

    def _blockers(self, rects: np.ndarray, own: int) -> int:
        """Bit set of the objects (other than ``own``) whose footprints meet ``rects``,
        with :data:`WALL` set when they reach into the shelf's walls."""
        if len(rects) == 0:
            return 0
        wall = int(WALL) if rects_overlap(rects, self.walls).any() else 0
        if len(self.objects) == 0:
            return wall
        hit = np.asarray(rects_overlap(rects, self.box_rects).any(axis=0))
        hit[own] = False
        return int((hit.astype(np.int64) * self.bits[: len(self.objects)]).sum()) | int(wall)

    def _blockers_many(self, rects: np.ndarray, own: int) -> np.ndarray:
        """(n,) bit sets of the objects (other than ``own``) meeting any of ``rects`` (n, r, 4)."""
        n, r = rects.shape[:2]
        if n == 0 or len(self.objects) == 0:
            return np.zeros(n, dtype=np.int64)
        flat = rects.reshape(-1, 4)
        empty = (flat[:, 2] <= flat[:, 0]) | (flat[:, 3] <= flat[:, 1])
        hit = np.asarray(rects_overlap(flat, self.box_rects) & ~empty[:, None])
        if 0 <= own < hit.shape[1]:  # (a tray item's own is beyond the shelf's objects)
            hit[:, own] = False
        hit = np.asarray(hit.reshape(n, r, -1).any(axis=1))
        walls = (rects_overlap(flat, self.walls).any(axis=1) & ~empty).reshape(n, r).any(axis=1)
        return (hit.astype(np.int64) * self.bits[None, : len(self.objects)]).sum(axis=1) | np.where(walls, WALL, 0)

    def _refused(self, i: int, kind: str) -> np.ndarray:
        """(r, 2) destination centres of the refused moves of ``kind`` of item ``i`` (an
        object, or a tray item for a replace): those whose source it stands on now."""
        out = [(np.asarray(m.dest_lo[:2]) + np.asarray(m.dest_hi[:2])) / 2.0
               for m, owner in zip(self.params.refused, self.refusal_owners, strict=True)
               if m.kind == kind and owner == i]
        return np.array(out).reshape(-1, 2)

    def _refusal_owners(self) -> list[int]:
        """Per refused move, the item standing where its source stood (-1: none)."""
        p = self.params
        n = len(self.objects)
        owners = []
        for m in p.refused:
            src_lo, src_hi = np.asarray(m.source_lo), np.asarray(m.source_hi)
            centre = (src_lo[:2] + src_hi[:2]) / 2.0
            if m.kind == REPLACE:  # the tray's own record: the item on the move's slot
                owners.append(next((n + t for t, item in enumerate(self.tray_items)
                                    if item.slot == m.object), -1))
                continue
            if n == 0:
                owners.append(-1)
                continue
            near = np.linalg.norm((self.lo[:, :2] + self.hi[:, :2]) / 2.0 - centre, axis=1)
            overlap = footprint_overlap(self.lo, self.hi, src_lo, src_hi)
            as_wide = np.abs((self.hi[:, 1] - self.lo[:, 1]) - (src_hi[1] - src_lo[1])) <= (
                p.refused_source_width)
            match = (near <= p.refused_source_radius) | (as_wide & (overlap >= p.refused_source_overlap))
            if not match.any():
                owners.append(-1)
                continue
            # The most overlapping match (ties: the nearest centre).
            order = np.lexsort((near, -overlap))
            owners.append(int(next(j for j in order if match[j])))
        return owners

    def _crowds(self, lo: np.ndarray, hi: np.ndarray, own: int) -> np.ndarray:
        """(n,) bool: the boxes ``lo..hi`` come within ``object_clearance`` of another
        object's box (perception would merge the two)."""
        others = np.arange(len(self.objects)) != own
        if not others.any():
            return np.zeros(len(lo), dtype=bool)
        c = self.params.object_clearance
        rects = box_rects(lo, hi) + np.array([[-c, -c, c, c]])
        return np.asarray(rects_overlap(rects, self.box_rects[others]).any(axis=1))

    def _spoils(self, lo: np.ndarray, hi: np.ndarray, own: int, every: bool = False) -> np.ndarray:
        """(n,) bool: the boxes ``lo..hi`` would hide part of, or stand in the grasp path
        of, another object that is movable now (``every``: or hidden or blocked now, but
        within the hand's reach: it would be walled in for when it is uncovered)."""
        out = np.zeros(len(lo), dtype=bool)
        rects = box_rects(lo, hi)
        for j in range(len(self.objects)):
            if j == own:
                continue
            if every:
                if self.access_blockers[j] & WALL:
                    continue
            elif self.hidden_by[j] != 0 or self.access_blockers[j] != 0:
                continue
            out |= segments_hit_boxes(self.eye, self.face_points[j], lo, hi).any(axis=0)
            if len(self.access_rects[j]):
                out |= rects_overlap(rects, self.access_rects[j]).any(axis=1)
        return out

    def _push_with(self, o: ObjectBox, hand: FrontHand, sign: np.ndarray, dy: np.ndarray,
                   strip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pushes of ``o`` by ``dy`` (n,) with ``hand``: (n,) bool, the robot's reach model
        reaches where each starts and ends (all, without a model), and (n, 4, 4) the
        footprints that must stay clear: the newly covered ``strip`` and push_rects."""
        p = self.params
        n = len(dy)
        sz = self.belief.support_z
        pose_pos = push_pose(o.lo, o.hi, 1.0, hand, support_z=sz)
        pose_neg = push_pose(o.lo, o.hi, -1.0, hand, support_z=sz)
        y_hand = np.where(sign > 0, pose_pos.y_start, pose_neg.y_start)
        y0, y1 = np.minimum(y_hand, y_hand + dy), np.maximum(y_hand, y_hand + dy)
        x_tip = pose_pos.x_tip
        ok = np.ones(n, dtype=bool)
        if p.reach is not None:  # where the push starts and where it ends
            ok &= p.reach.reachable("push", np.full(n, x_tip), y_hand, hand.approach)
            ok &= p.reach.reachable("push", np.full(n, x_tip), y_hand + dy, hand.approach)
        z = np.zeros(n)
        x_out = p.layout.front_x - OUTSIDE
        fingers, housing = hand.pusher_finger_half_width, hand.pusher_half_width
        wrist = hand.pusher_wrist_half_width
        # push_rects, for every candidate at once.
        r = np.stack([
            strip,
            np.stack([z + x_tip - hand.pusher_housing_behind, y0 - fingers,
                      z + x_tip + hand.pusher_reach, y1 + fingers], 1),
            np.stack([z + x_out, y0 - housing, z + x_tip + hand.pusher_housing_reach,
                      y1 + housing], 1),
            np.stack([z + x_out, y0 - wrist, z + x_tip - hand.pusher_wrist_behind,
                      y1 + wrist], 1),
        ], axis=1)
        return ok, r

    def _reach_behind(self, lo: np.ndarray, hi: np.ndarray,
                      hands: Sequence[FrontHand]) -> np.ndarray:
        """(n,) bool: the hand reaches a grasp just behind the boxes ``lo..hi`` (the grasp
        target of an object standing right behind one, across its width and the open
        fingers' half span beyond): only then can a box stranded there wall anything in.
        Behind the second row of an outer column the robot reaches nothing, so a push
        against the wall there costs nothing (and often uncovers the corner)."""
        reach = self.params.reach
        if reach is None:
            return np.ones(len(lo), dtype=bool)
        out = np.zeros(len(lo), dtype=bool)
        t = np.linspace(0.0, 1.0, 7)[None, :]
        for h in hands:
            m = h.max_opening / 2.0
            ys = (lo[:, 1:2] - m) + t * (hi[:, 1:2] - lo[:, 1:2] + 2 * m)  # (n, 7)
            x = np.repeat(hi[:, 0] + self.params.clearance + h.grasp_depth, ys.shape[1])
            out |= reach.reachable("grasp", x, ys.ravel(), h.approach).reshape(ys.shape).any(axis=1)
        return out

    def _push_back_fits(self, dlo: np.ndarray, dhi: np.ndarray, sign: np.ndarray,
                        hand: FrontHand) -> np.ndarray:
        """(n,) bool: at the destinations ``dlo..dhi`` of pushes along ``sign``, the turned
        hand still fits (and reaches) on the far side, to push the object back: the shelf's
        walls are there for good, so a push-only box slid against a side wall can never be
        pulled out of the corner column again, and walls in whatever stands behind it."""
        if len(dlo) == 0:
            return np.zeros(0, dtype=bool)
        # A push keeps the object's depth and height: one x for every destination.
        x_tip = push_pose(dlo[0], dhi[0], 1.0, hand, support_z=self.belief.support_z).x_tip
        gap = 0.005  # push_pose's
        fingers = hand.pusher_finger_half_width
        y_back = np.where(sign > 0, dhi[:, 1] + fingers + gap, dlo[:, 1] - fingers - gap)
        n = len(y_back)
        x_out = self.params.layout.front_x - OUTSIDE
        rects = np.concatenate([
            np.stack([np.full(n, x_tip - hand.pusher_housing_behind), y_back - fingers,
                      np.full(n, x_tip + hand.pusher_reach), y_back + fingers], 1),
            np.stack([np.full(n, x_out), y_back - hand.pusher_half_width,
                      np.full(n, x_tip + hand.pusher_housing_reach),
                      y_back + hand.pusher_half_width], 1),
            np.stack([np.full(n, x_out), y_back - hand.pusher_wrist_half_width,
                      np.full(n, x_tip - hand.pusher_wrist_behind),
                      y_back + hand.pusher_wrist_half_width], 1)])
        empty = (rects[:, 2] <= rects[:, 0]) | (rects[:, 3] <= rects[:, 1])
        hits = rects_overlap(rects, self.walls).any(axis=1) & ~empty
        ok = np.asarray(~np.asarray(hits).reshape(3, n).any(axis=0), dtype=bool)
        if self.params.reach is not None:
            ok &= self.params.reach.reachable("push", np.full(n, x_tip), y_back, hand.approach)
        return ok

    def _place_candidates(self, o: ObjectBox, hand: FrontHand) -> tuple[
            np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Candidate places of the box ``o`` anywhere on the shelf, put down by ``hand``:
        the boxes there (lo, hi), whether each is valid so far (free footprint, far enough,
        within reach, the hand through known-free space) and the footprints that must stay
        clear (n, 5, 4). None when the box does not fit on the shelf at all."""
        p = self.params
        blo, bhi = self.belief.box_lo, self.belief.box_hi
        x_out = p.layout.front_x - OUTSIDE
        depth, width = o.hi[0] - o.lo[0], o.hi[1] - o.lo[1]
        n = p.candidates_per_destination * p.k_v
        x_hi = bhi[0] - depth / 2 - p.clearance
        x_lo = blo[0] + depth / 2 + p.clearance
        y_lo, y_hi = blo[1] + width / 2 + p.clearance, bhi[1] - width / 2 - p.clearance
        if x_hi <= x_lo or y_hi <= y_lo:
            return None
        cx = x_lo + self.rng.random(n) * (x_hi - x_lo)
        cy = y_lo + self.rng.random(n) * (y_hi - y_lo)
        shift = np.stack([cx - o.center[0], cy - o.center[1], np.zeros(n)], axis=1)
        dlo, dhi = o.lo[None] + shift, o.hi[None] + shift
        c = p.clearance
        footprint = np.stack([dlo[:, 0] - c, dlo[:, 1] - c, dhi[:, 0] + c, dhi[:, 1] + c],
                             axis=1)
        ok = np.hypot(shift[:, 0], shift[:, 1]) >= p.min_displacement
        ok &= self.free_map.free(footprint)
        xg = dlo[:, 0] + min(hand.grasp_depth, depth / 2.0)
        if p.reach is not None:  # the place: the grasp pose at the destination
            ok &= p.reach.reachable("grasp", xg, cy, hand.approach)
        # The hand placing it reaches through known-free space only: deep in the
        # shelf, a hand passing unseen space beside the destination would meet
        # what hides there (and the object placed there could wall it in).
        ok &= self._corridor_free(xg, cy, hand)
        span = hand.finger_half_span(width)
        z = np.zeros(n)
        r = np.stack([
            np.stack([z + x_out, dlo[:, 1], dhi[:, 0], dhi[:, 1]], 1),  # carried in
            np.stack([z + x_out, cy - span, xg + hand.finger_reach, cy + span], 1),
            np.stack([z + x_out, cy - hand.palm_half_width, xg - hand.palm_behind,
                      cy + hand.palm_half_width], 1),
            np.stack([z + x_out, cy - hand.wrist_half_width, xg - hand.wrist_behind,
                      cy + hand.wrist_half_width], 1),
            footprint], axis=1)
        return dlo, dhi, ok, r

    def _sample_destinations(self) -> _Destinations:
        p = self.params
        objs: list[int] = []
        kinds: list[str] = []
        los: list[np.ndarray] = []
        his: list[np.ndarray] = []
        rects: list[np.ndarray] = []
        blo, bhi = self.belief.box_lo, self.belief.box_hi

        def keep(i: int, o: ObjectBox, kind: str, dlo: np.ndarray, dhi: np.ndarray,
                 ok: np.ndarray, r: np.ndarray) -> None:
            """The first ``k_v`` candidates that pass the checks against other objects."""
            refused = self._refused(i, kind)
            if len(refused):
                centre = (dlo[:, :2] + dhi[:, :2]) / 2.0
                near = np.linalg.norm(centre[:, None] - refused[None], axis=2)
                ok = ok & (near > p.refused_radius).all(axis=1)
            cand = np.flatnonzero(ok)
            cand = cand[self._blockers_many(r[cand], i) == 0]
            places = kind in ("pick", REPLACE)
            if places and len(cand) and p.object_clearance > p.clearance:
                cand = cand[~self._crowds(dlo[cand], dhi[cand], i)]
            if p.keep_others_movable and len(cand):
                cand = cand[~self._spoils(dlo[cand], dhi[cand], i,
                                          every=places and p.keep_hidden_movable)]
            for k in cand[: p.k_v]:
                objs.append(i)
                kinds.append(kind)
                los.append(dlo[k])
                his.append(dhi[k])
                rr = r[k]
                rects.append(rr[(rr[:, 2] > rr[:, 0]) & (rr[:, 3] > rr[:, 1])])

        # Removes while the tray has a free slot, or can have one (a replace first).
        can_remove = p.tray_slots > 0 or bool(self.tray_items)
        for i, o in enumerate(self.objects):
            hand = self.hands[i]  # a move keeps the hand it picks the object with
            n = p.candidates_per_destination * p.k_v
            if self.graspable[i]:
                placed = self._place_candidates(o, hand)
                if placed is None:
                    continue
                dlo, dhi, ok, r = placed
                kind = "pick"
            elif o.hi[2] - self.belief.support_z >= p.min_push_height:
                mag = p.min_push + self.rng.random(n) * (p.max_push - p.min_push)
                sign = np.where(self.rng.random(n) < 0.5, -1.0, 1.0)
                dy = sign * mag
                dlo = o.lo[None] + np.stack([np.zeros(n), dy, np.zeros(n)], 1)
                dhi = o.hi[None] + np.stack([np.zeros(n), dy, np.zeros(n)], 1)
                c = p.clearance
                ok = (dlo[:, 1] >= blo[1] + c) & (dhi[:, 1] <= bhi[1] - c)
                # The newly covered strip; the hand pushes from the far side.
                strip = np.stack([np.full(n, o.lo[0] - c),
                                  np.where(sign > 0, o.hi[1], dlo[:, 1] - c),
                                  np.full(n, o.hi[0] + c),
                                  np.where(sign > 0, dhi[:, 1] + c, o.lo[1])], axis=1)
                # Its front must be seen free (push_front); behind, the object's own shadow
                # hides the space beside it, which must only hold no known object.
                ok &= self.free_map.free(push_front(strip, o, sign, self.voxels.grid.size))
                # Each push with the hand the robot takes for it (the primitive's choice): the
                # level one where it reaches the push's start and end, else the pitched one.
                hands = (hand,) if p.reach is None else (p.hand, p.pitched_hand)
                taken = np.zeros(n, dtype=bool)
                r = np.zeros((n, 4, 4))
                for h in hands:
                    reach_h, r_h = self._push_with(o, h, sign, dy, strip)
                    use = reach_h & ~taken
                    r[use] = r_h[use]
                    taken |= use
                ok &= taken
                if p.keep_pushes_reversible:
                    back = ~self._reach_behind(dlo, dhi, hands)
                    for h in hands:  # with either hand
                        back |= self._push_back_fits(dlo, dhi, sign, h)
                    ok &= back
                kind = "push"
            else:
                continue
            if kind == "pick" and can_remove and not len(self._refused(i, REMOVE)):
                # Off the shelf to the tray (first: of equal gains, the move that walls
                # nothing in, not even what is still unseen): the box stands on the tray,
                # outside every line of sight into the shelf, and hides or blocks nothing.
                tx, ty = p.tray.slot_xy(0)
                shift = np.array([tx - o.center[0], ty - o.center[1], p.tray.top_z - o.lo[2]])
                objs.append(i)
                kinds.append(REMOVE)
                los.append(o.lo + shift)
                his.append(o.hi + shift)
                rects.append(np.zeros((0, 4)))
            keep(i, o, kind, dlo, dhi, ok, r)
        # Replaces: a tray object placed like a pick, with the level hand, anywhere the
        # hand puts it through known-free space without hiding or walling in an object.
        n_obj = len(self.objects)
        for t, item in enumerate(self.tray_items):
            o = self.tray_box(item, on_support=True)
            placed = self._place_candidates(o, p.hand)
            if placed is not None:
                keep(n_obj + t, o, REPLACE, *placed)
        lo = np.array(los).reshape(-1, 3)
        hi = np.array(his).reshape(-1, 3)
        occ = segments_hit_boxes(self.eye, self.centers, lo, hi)
        hides_face = np.zeros((len(lo), self.n_items), dtype=bool)
        blocks = np.zeros((len(lo), self.n_items), dtype=bool)
        removes = np.array([k == REMOVE for k in kinds], dtype=bool)
        if len(lo):
            drects = box_rects(lo, hi)
            for j in range(n_obj):
                hides_face[:, j] = segments_hit_boxes(self.eye, self.face_points[j], lo, hi).any(0)
                if len(self.access_rects[j]):
                    blocks[:, j] = rects_overlap(drects, self.access_rects[j]).any(axis=1)
            occ[:, removes] = False
            hides_face[removes] = False
            blocks[removes] = False
        obj_arr = np.array(objs, dtype=np.int64)
        return _Destinations(obj_arr, kinds, lo, hi, rects, occ, hides_face, blocks,
                             [np.flatnonzero(obj_arr == i) for i in range(self.n_items)],
                             self._first_ok(kinds))

    def _first_ok(self, kinds: Sequence[str]) -> np.ndarray:
        """(n,) bool: the destination may be a plan's first move (a remove needs a free
        tray slot now; with the tray full only after a replace)."""
        return np.array([k != REMOVE or self.params.tray_slots > 0 for k in kinds], dtype=bool)

    def tray_box(self, item: TrayItem, on_support: bool = False) -> ObjectBox:
        """The box of a tray object standing on its slot (what a replace takes back), or
        (``on_support``) at the slot's x, y but on the shelf's support, to place it from."""
        x, y = self.params.tray.slot_xy(item.slot)
        dx, dy, h = item.size
        z = self.belief.support_z if on_support else self.params.tray.top_z
        lo, hi = np.array([x - dx / 2, y - dy / 2, z]), np.array([x + dx / 2, y + dy / 2, z + h])
        return ObjectBox(-1 - item.slot, lo, hi, lo, hi, np.zeros(3), 0)

    # ------------------------------------------------------------------ feasibility

    def movable_now(self) -> np.ndarray:
        """(N,) bool: thesis 3.4.1 planning b, and at least one valid destination."""
        return self.movable_items()[: len(self.objects)]

    def movable_items(self) -> np.ndarray:
        """(N + T,) bool: :meth:`movable_now`, then the tray items a replace can put back."""
        return np.array([self.hidden_by[i] == 0 and self.access_blockers[i] == 0
                         and len(self.dest.of_object[i]) > 0 for i in range(self.n_items)],
                        dtype=bool)

    def movable_after(self, d1: int) -> np.ndarray:
        """(N,) bool: movable once the first move (destination ``d1``) has been made."""
        o1 = int(self.dest.obj[d1])
        keep = ~self.bits[o1]
        out = np.zeros(len(self.objects), dtype=bool)
        for j in range(len(self.objects)):
            if j == o1 or len(self.dest.of_object[j]) == 0:
                continue
            out[j] = ((self.hidden_by[j] & keep) == 0 and (self.access_blockers[j] & keep) == 0
                      and not self.dest.hides_face[d1, j] and not self.dest.blocks_access[d1, j])
        return out

    def compatible(self, d1: int, d2s: np.ndarray) -> np.ndarray:
        """(len(d2s),) bool: destination ``d2`` is still valid with the first object at ``d1``."""
        if len(d2s) == 0:
            return np.zeros(0, dtype=bool)
        c = self.params.clearance
        r1 = box_rects(self.dest.lo[d1], self.dest.hi[d1])
        r1 = r1 + np.array([[-c, -c, c, c]])
        out = np.ones(len(d2s), dtype=bool)
        oc = max(c, self.params.object_clearance)
        b1 = box_rects(self.dest.lo[d1], self.dest.hi[d1]) + np.array([[-oc, -oc, oc, oc]])
        first_removes = self.dest.kind[d1] == REMOVE
        # Free tray slots once the first move is made (a replace frees one).
        slots = self.params.tray_slots - int(first_removes) + int(self.dest.kind[d1] == REPLACE)
        for k, d2 in enumerate(d2s):
            kind = self.dest.kind[d2]
            if kind == REMOVE:  # needs a free tray slot after the first move
                out[k] = slots >= 1
            elif not first_removes:  # an object on the tray is in nobody's way
                out[k] = not rects_overlap(self.dest.rects[d2], r1).any()
                if kind == "pick" and out[k]:  # a place keeps object_clearance
                    out[k] = not rects_overlap(box_rects(self.dest.lo[d2], self.dest.hi[d2]),
                                               b1).any()
        return out

    # ------------------------------------------------------------------ gain

    def _incidence(self, removed_bits: int) -> tuple[np.ndarray, sparse.csr_matrix, np.ndarray]:
        """Samples that removing ``removed_bits`` could reveal, their point-voxel incidence
        (rows: those samples, columns: used voxels, values: point counts) and point counts."""
        ok = (self.msv & ~np.int64(removed_bits)) == 0
        counts = ok.sum(axis=1)
        rel = np.flatnonzero(counts >= self.params.min_visible)
        cols = self.sv[rel][ok[rel]]  # row-major: the rows' points in order, so CSR directly
        indptr = np.concatenate([[0], np.cumsum(counts[rel])])
        a = sparse.csr_matrix((np.ones(len(cols), dtype=np.float32), cols, indptr),
                              shape=(len(rel), len(self.used_voxels)))
        return rel, a, counts[rel].astype(np.float32)

    def _single(self, o: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For object ``o``: destination indices, revealed counts per destination, and the
        (samples x destinations) bool of which sample each destination reveals."""
        ds = self.dest.of_object[o]
        rel, a, cnt = self._incidence(int(self.bits[o]))
        if len(ds) == 0 or len(rel) == 0:
            return ds, np.zeros(len(ds), dtype=np.int64), np.zeros((self.k, len(ds)), bool)
        blocked = np.asarray(a @ self.dest.occ_f[:, ds])
        revealed = (cnt[:, None] - blocked) >= self.params.min_visible
        full = np.zeros((self.k, len(ds)), dtype=bool)
        full[rel] = revealed
        return ds, revealed.sum(axis=0), full

    def _plan(self, dests: Sequence[int], revealed: int, horizon: int, evaluated: int,
              t0: float, stats: dict[str, Any] | None = None) -> ShelfPlan:
        moves = tuple(self.move(d) for d in dests)
        return ShelfPlan(moves, revealed / self.k if self.k else 0.0, int(revealed), self.k,
                         horizon, seconds=time.perf_counter() - t0 + self.build_seconds,
                         evaluated=evaluated, stats={**self.timings, **(stats or {})})

    def move(self, d: int) -> Move:
        """Destination ``d`` as a move (a replace's ``object`` is its tray slot)."""
        i = int(self.dest.obj[d])
        if i < len(self.objects):
            o, ident = self.objects[i], self.objects[i].id
        else:
            item = self.tray_items[i - len(self.objects)]
            o, ident = self.tray_box(item), item.slot

        def point(v: np.ndarray) -> tuple[float, float, float]:
            return float(v[0]), float(v[1]), float(v[2])

        return Move(ident, self.dest.kind[d], point(o.lo), point(o.hi), point(self.dest.lo[d]),
                    point(self.dest.hi[d]))

    def best_plan(self, horizon: int) -> ShelfPlan:
        """The shortest sequence of at most ``horizon`` moves with the most gain (exact)."""
        if horizon < 1:
            raise ValueError(f"horizon must be at least 1, got {horizon}")
        t0 = time.perf_counter()
        if self.k == 0:
            return ShelfPlan((), 0.0, 0, 0, horizon, exhausted=True, reason=NOT_HERE,
                             seconds=time.perf_counter() - t0 + self.build_seconds, stats=dict(self.timings))
        movable = np.flatnonzero(self.movable_items())
        if len(movable) == 0:
            return ShelfPlan((), 0.0, 0, self.k, horizon, exhausted=True, reason=NO_MOVES,
                             seconds=time.perf_counter() - t0 + self.build_seconds, stats=dict(self.timings))
        if horizon >= 3:
            return search_exhaustive(self, horizon)
        singles = {int(o): self._single(int(o)) for o in movable}
        best: tuple[int, list[int]] = (0, [])
        evaluated = 0
        for o in movable:
            ds, gains, _ = singles[int(o)]
            gains = np.where(self.dest.first_ok[ds], gains, -1)  # (a remove with the tray full)
            evaluated += len(ds)
            if len(ds) and int(gains.max()) > best[0]:
                best = (int(gains.max()), [int(ds[int(np.argmax(gains))])])
        if horizon == 1:
            return self._plan(best[1], best[0], 1, evaluated, t0)
        return self._best_pair(movable, singles, best, evaluated, t0)

    def _best_pair(self, movable: np.ndarray, singles: dict[int, Any],
                   best: tuple[int, list[int]], evaluated: int, t0: float) -> ShelfPlan:
        """Horizon 2 by branch and bound (see the module docstring)."""
        m = self.params.min_visible
        candidates: list[tuple[int, int, int, int]] = []  # (-bound, o1, o2, d1)
        pair_data: dict[tuple[int, int], tuple[Any, ...]] = {}
        n = len(self.objects)  # second moves: the shelf's objects (a replace adds no gain)
        for o1 in movable:
            o1 = int(o1)
            ds1, gains1, full1 = singles[o1]
            if len(ds1) == 0 or not self.dest.first_ok[ds1].any():
                continue
            first_ok = self.dest.first_ok[ds1]
            for o2 in range(n):
                if o2 == o1 or len(self.dest.of_object[o2]) == 0:
                    continue
                keep = ~self.bits[o1]
                if (self.hidden_by[o2] & keep) != 0 or (self.access_blockers[o2] & keep) != 0:
                    continue
                bits = int(self.bits[o1] | self.bits[o2])
                rel, a, cnt = self._incidence(bits)
                if len(rel) == 0:
                    continue
                after1 = cnt[:, None] - np.asarray(a @ self.dest.occ_f[:, ds1])
                r1 = full1[rel]  # (rel, d1): revealed by the first move already
                bound = gains1 + ((after1 >= m) & ~r1).sum(axis=0)
                pair_data[(o1, o2)] = (rel, a, cnt, after1, r1)
                for j, b in enumerate(bound):
                    if b > best[0] and first_ok[j]:
                        candidates.append((-int(b), o1, o2, j))
        candidates.sort()
        expanded = 0
        for neg_bound, o1, o2, j in candidates:
            if -neg_bound <= best[0]:
                break
            ds1, gains1, _ = singles[o1]
            d1 = int(ds1[j])
            if not self.movable_after(d1)[o2]:
                continue
            ds2 = self.dest.of_object[o2]
            ok = self.compatible(d1, ds2)
            if not ok.any():
                continue
            rel, a, cnt, after1, r1 = pair_data[(o1, o2)]
            rows = np.flatnonzero((after1[:, j] >= m) & ~r1[:, j])
            expanded += 1
            evaluated += int(ok.sum())
            if len(rows) == 0:
                continue
            z = (self.dest.occ[:, ds2] | self.dest.occ[:, [d1]]).astype(np.float32)
            seen = (cnt[rows, None] - np.asarray(a[rows] @ z)) >= m
            total = int(gains1[j]) + seen.sum(axis=0)
            total[~ok] = -1
            k = int(np.argmax(total))
            if total[k] > best[0]:
                best = (int(total[k]), [d1, int(ds2[k])])
        stats = {"bound_candidates": len(candidates), "expanded_first_moves": expanded}
        return self._plan(best[1], best[0], 2, evaluated, t0, stats)

    # ------------------------------------------------------------------ for exhaustive search

    def revealed_by(self, placed: Sequence[int], removed_bits: int) -> np.ndarray:
        """(k,) bool: samples in view once the objects ``removed_bits`` have left and the
        destinations ``placed`` are occupied (the definition the fast paths implement)."""
        ok = (self.msv & ~np.int64(removed_bits)) == 0
        for d in placed:
            ok &= ~self.dest.occ[self.sv, d]
        return ok.sum(axis=1) >= self.params.min_visible


def search_exhaustive(problem: SearchProblem, horizon: int) -> ShelfPlan:
    """Every sequence of at most ``horizon`` moves, one by one (each object at most once):
    the reference for the fast searches, and the search for horizons of 3 and more."""
    t0 = time.perf_counter()
    p = problem
    if p.k == 0:
        return ShelfPlan((), 0.0, 0, 0, horizon, exhausted=True, reason=NOT_HERE)
    evaluated = 0
    best: tuple[int, int, tuple[int, ...]] = (0, 0, ())

    def valid_moves(placed: tuple[int, ...], removed: int) -> list[int]:
        out = []
        for o in range(p.n_items):
            if removed & int(p.bits[o]):
                continue
            keep = ~np.int64(removed)
            if (p.hidden_by[o] & keep) != 0 or (p.access_blockers[o] & keep) != 0:
                continue
            if any(p.dest.hides_face[d, o] or p.dest.blocks_access[d, o] for d in placed):
                continue
            # Free tray slots: the tray's, less the removes so far, plus the replaces.
            slots = p.params.tray_slots + sum((p.dest.kind[q] == REPLACE) - (p.dest.kind[q] == REMOVE)
                                              for q in placed)
            for d in p.dest.of_object[o]:
                if p.dest.kind[d] == REMOVE:  # on the tray it is in nobody's way
                    if slots >= 1:
                        out.append(int(d))
                    continue
                if all(p.compatible(q, np.array([d]))[0] for q in placed):
                    out.append(int(d))
        return out

    def recurse(placed: tuple[int, ...], removed: int, revealed: np.ndarray, depth: int) -> None:
        nonlocal best, evaluated
        for d in valid_moves(placed, removed):
            o = int(p.dest.obj[d])
            new_placed, new_removed = (*placed, d), removed | int(p.bits[o])
            now = revealed | p.revealed_by(new_placed, new_removed)
            evaluated += 1
            gain = int(now.sum())
            length = len(new_placed)
            if gain > best[0] or (gain == best[0] and gain > 0 and length < best[1]):
                best = (gain, length, new_placed)
            if depth > 1:
                recurse(new_placed, new_removed, now, depth - 1)

    recurse((), 0, np.zeros(p.k, dtype=bool), horizon)
    if not valid_moves((), 0):
        return ShelfPlan((), 0.0, 0, p.k, horizon, exhausted=True, reason=NO_MOVES,
                         seconds=time.perf_counter() - t0)
    return p._plan(best[2], best[0], horizon, evaluated, t0)


# --------------------------------------------------------------------------- the tree's step


def random_plan(problem: SearchProblem, rng: np.random.Generator) -> ShelfPlan:
    """Random baseline: one valid move drawn uniformly (its gain reported, not used)."""
    t0 = time.perf_counter()
    if problem.k == 0:
        return ShelfPlan((), 0.0, 0, 0, 1, exhausted=True, reason=NOT_HERE)
    movable = np.flatnonzero(problem.movable_items())
    options = [int(d) for o in movable for d in problem.dest.of_object[int(o)]
               if problem.dest.first_ok[d]]
    if not options:
        return ShelfPlan((), 0.0, 0, problem.k, 1, exhausted=True, reason=NO_MOVES)
    d = options[int(rng.integers(len(options)))]
    o = int(problem.dest.obj[d])
    gain = int(problem.revealed_by([d], int(problem.bits[o])).sum())
    return problem._plan([d], gain, 1, 1, t0)


def thesis_rules(params: SearchParams) -> SearchParams:
    """``params`` with only the thesis' rules for destinations (free, no collision, within
    reach): places may hide or block other objects and stand next to them, pushes may
    strand an object against a side wall."""
    return replace(params, keep_others_movable=False, keep_hidden_movable=False,
                   keep_pushes_reversible=False, object_clearance=params.clearance,
                   thesis_last_resort=False)


def plan_step(planner: str, belief: ShelfBelief, horizon: int, params: SearchParams,
              rng: np.random.Generator, max_horizon: int = 2) -> tuple[ShelfPlan, SearchProblem]:
    """One planning step for the tree (:func:`_plan_once`). With ``seen_free_stays_free``,
    a step that would end the search plans once more on the thesis' free state (space
    under a box counts as free only once the box leaves): its gains are those of the
    boxes put onto space seen free, and moving such a box can still free a way to what
    it walls in. The search ends only when that finds nothing either."""
    plan, problem = _plan_once(planner, belief, horizon, params, rng, max_horizon)
    if not (plan.exhausted and params.seen_free_stays_free):
        return plan, problem
    alt, alt_problem = _plan_once(planner, belief, horizon,
                                  replace(params, seen_free_stays_free=False), rng, max_horizon)
    if alt.exhausted:
        return plan, problem
    return replace(alt, seconds=alt.seconds + plan.seconds,
                   stats={**alt.stats, "footprints_hidden": True}), alt_problem


def _plan_once(planner: str, belief: ShelfBelief, horizon: int, params: SearchParams,
               rng: np.random.Generator, max_horizon: int = 2) -> tuple[ShelfPlan, SearchProblem]:
    """One planning step for the tree: the named planner at the current horizon, and the
    problem it searched (its samples and movable objects, for recordings).

    ``adaptive``: the best plan at ``horizon``; below ``max_horizon`` a plan revealing
    less than ``min_gain`` of the samples comes back empty, so the tree raises the
    horizon (Algorithm 1 lines 12-14: the thesis' zero gain, here with a small
    threshold against slivers along shadow edges); at ``max_horizon`` any gain is
    taken and zero gain is ``exhausted``. ``greedy``: horizon 1, zero gain is final. ``random``: one random
    valid move. Every planner stops with ``target not here`` when no target pose is
    left, and with ``no valid moves`` when nothing can be moved.

    With ``keep_pushes_reversible``, a push that leaves its object against a side wall is
    a last resort (adaptive and greedy): planned only when, at the longest horizon (or
    with nothing else to move), no other plan reveals ``min_gain`` of the samples, and
    then only if it reveals more. With ``thesis_last_resort``, a step that would end the
    search (no gain at all there) plans once more with the thesis' destination rules
    only (:func:`thesis_rules`); the search ends only when that finds no gain either.
    """
    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {PLANNERS}, got {planner!r}")
    problem = SearchProblem.build(belief, params, rng)
    if planner == "random":
        return random_plan(problem, rng), problem
    h = 1 if planner == "greedy" else int(horizon)
    plan = problem.best_plan(h)
    longest = planner == "greedy" or h >= max_horizon
    if (params.keep_pushes_reversible and plan.reason != NOT_HERE and plan.gain < params.min_gain
            and (longest or plan.exhausted) and not problem.graspable.all()):
        # The last resort before giving up: pushes that leave an object against a side wall.
        bold = SearchProblem.build(belief, replace(params, keep_pushes_reversible=False), rng)
        alt = bold.best_plan(h)
        if alt.gain > plan.gain:
            plan = replace(alt, seconds=alt.seconds + plan.seconds, stats={
                **alt.stats, "irreversible_pushes": True})
            problem = bold
    if (params.thesis_last_resort and plan.reason != NOT_HERE and plan.gain <= 0
            and (longest or plan.exhausted)):
        # Before giving up: the thesis' own rules for destinations.
        lenient = SearchProblem.build(belief, thesis_rules(params), rng)
        alt = lenient.best_plan(h)
        if alt.gain > 0:
            plan = replace(alt, seconds=alt.seconds + plan.seconds, stats={
                **alt.stats, "thesis_rules": True})
            problem = lenient
    if plan.exhausted:
        return plan, problem
    if plan.gain > 0 and (longest or plan.gain >= params.min_gain):
        return plan, problem
    if longest:
        return ShelfPlan((), 0.0, 0, plan.samples, h, exhausted=True,
                         reason=NO_GAIN if planner == "greedy" else NO_MOVES,
                         seconds=plan.seconds, evaluated=plan.evaluated,
                         stats=plan.stats), problem
    # Not worth a move at this horizon: no plan, so the tree raises the horizon.
    return ShelfPlan((), plan.gain, plan.revealed, plan.samples, h, seconds=plan.seconds,
                     evaluated=plan.evaluated, stats=plan.stats), problem
