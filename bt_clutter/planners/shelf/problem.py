"""One planning iteration's search problem on a belief and its exact search (thesis 3.4.1
planning e and f): lines of sight, movable objects, sampled moves, the gain of a move
sequence, the best plan by branch and bound, and the exhaustive reference search."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import sparse

from bt_clutter.beliefs.shelf import Move, ObjectBox, ShelfBelief
from bt_clutter.domain.shelf import TARGET
from bt_clutter.geometry.shelf import (
    FreeMap,
    across_width,
    box_rects,
    grasp_rects,
    grasp_x,
    occluder_masks,
    rects_overlap,
    segments_hit_boxes,
    wall_rects,
)
from bt_clutter.geometry.shelf_moves import interior_bounds
from bt_clutter.planners.shelf.fetch_objective import PlaceCosts, fetch_scores
from bt_clutter.planners.shelf.moves import MoveSampling
from bt_clutter.planners.shelf.samples import sample_target_poses
from bt_clutter.planners.shelf.settings import (
    NO_MOVES,
    NOT_HERE,
    REMOVE,
    REPLACE,
    WALL,
    SearchParams,
    ShelfPlan,
    TrayItem,
)


class SearchProblem(MoveSampling):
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
        self.tray_items: list[TrayItem] = (list(params.tray.tray_items)
                                           if params.tray.tray_slots == 0 else [])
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
        unseen = (msv == 0).sum(axis=1) < params.gain.min_visible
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
        widest = params.hand.level.max_grasp_width if params.hand.max_grasp_width is None else (
            params.hand.max_grasp_width)
        self.graspable = np.array([o.width <= widest for o in self.objects], dtype=bool)
        self.box_rects = box_rects(self.lo, self.hi)
        self.walls = wall_rects(params.hand.layout)
        # The hand each object is moved with: level where it reaches, else pitched; None
        # beyond the reach of both (never movable: the wall bit makes that final).
        hands = [self._hand_for(i, o) for i, o in enumerate(self.objects)]
        self.hands = [params.hand.level if h is None else h for h in hands]
        inside = interior_bounds(params.hand.layout)
        self.access_rects = [grasp_rects(h, params.hand.layout.front_x, grasp_x(o, h),
                                         float(o.center[1]), across_width(
                                             h, o.lo, o.hi, TARGET.diagonal if o.is_target
                                             else None),
                                         inside=inside) if self.graspable[i] else np.zeros(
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
        self.remove_paths = {}
        self._spends: np.ndarray | None = None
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
                      and not self.dest.hides_face[d1, j] and not self.blocks_next(d1, j))
        return out

    def blocks_next(self, d1: int, j: int) -> bool:
        """Whether the box of move ``d1``, where it lands (``landing_margin``), stands in the
        grasp corridor of object ``j``."""
        after = self.dest.blocks_after
        return bool(self.dest.blocks_access[d1, j] if after is None else after[d1, j])

    def compatible(self, d1: int, d2s: np.ndarray) -> np.ndarray:
        """(len(d2s),) bool: destination ``d2`` is still valid with the first object at ``d1``."""
        if len(d2s) == 0:
            return np.zeros(0, dtype=bool)
        c = self.params.placement.clearance
        g = max(c, self.params.placement.landing_margin)  # where the first object lands
        r1 = box_rects(self.dest.lo[d1], self.dest.hi[d1])
        r1 = r1 + np.array([[-g, -g, g, g]])
        out = np.ones(len(d2s), dtype=bool)
        oc = max(c, self.params.placement.place_clearance)
        b1 = box_rects(self.dest.lo[d1], self.dest.hi[d1]) + np.array([[-oc, -oc, oc, oc]])
        first_removes = self.dest.kind[d1] == REMOVE
        # Free tray slots once the first move is made (a replace frees one).
        slots = (self.params.tray.tray_slots - int(first_removes)
                 + int(self.dest.kind[d1] == REPLACE))
        for k, d2 in enumerate(d2s):
            kind = self.dest.kind[d2]
            if kind == REMOVE:  # needs a free tray slot after the first move, reached clear
                out[k] = slots >= 1 and self.remove_path(int(d2), [d1]) is not None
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
        rel = np.flatnonzero(counts >= self.params.gain.min_visible)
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
        revealed = (cnt[:, None] - blocked) >= self.params.gain.min_visible
        full = np.zeros((self.k, len(ds)), dtype=bool)
        full[rel] = revealed
        return ds, revealed.sum(axis=0), full

    def _plan(self, dests: Sequence[int], revealed: int, horizon: int, evaluated: int,
              t0: float, stats: dict[str, Any] | None = None) -> ShelfPlan:
        moves = tuple(self.move(d, dests[:k]) for k, d in enumerate(dests))
        return ShelfPlan(moves, revealed / self.k if self.k else 0.0, int(revealed), self.k,
                         horizon, seconds=time.perf_counter() - t0 + self.build_seconds,
                         evaluated=evaluated, stats={**self.timings, **(stats or {})})

    def move(self, d: int, before: Sequence[int] = ()) -> Move:
        """Destination ``d`` as a move (a replace's ``object`` is its tray slot), made after
        the moves ``before`` (a remove's slot and hand depend on the tray then)."""
        i = int(self.dest.obj[d])
        if i < len(self.objects):
            o, ident = self.objects[i], self.objects[i].id
        else:
            item = self.tray_items[i - len(self.objects)]
            o, ident = self.tray_box(item), item.slot

        def point(v: np.ndarray) -> tuple[float, float, float]:
            return float(v[0]), float(v[1]), float(v[2])

        approach, slot = self.dest.approach[d], -1
        if self.dest.kind[d] == REMOVE:
            path = self.remove_path(d, before)
            if path is not None:
                approach, slot = path.approach, int(path.tray_slot or 0)
        return Move(ident, self.dest.kind[d], point(o.lo), point(o.hi), point(self.dest.lo[d]),
                    point(self.dest.hi[d]), approach, slot)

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
        # A plan's score: the samples it reveals (with a fetch to follow, fetch_weight:
        # those left with their grasp path clear count more, planners/shelf/fetch_objective)
        # less tray_slot_cost per remove (the tray's slots kept for what has no place as
        # good); the most score wins, of equal scores the shorter plan. Only plans that
        # reveal something count.
        cost = self.slot_cost
        weight = self.params.gain.fetch_weight
        fetch = fetch_scores(self, singles, weight) if weight > 0 else {}
        best_score = -np.inf
        evaluated = 0
        for o in movable:
            ds, gains, _ = singles[int(o)]
            gains = np.where(self.dest.first_ok[ds], gains, -1)  # (a remove with the tray full)
            evaluated += len(ds)
            if not len(ds):
                continue
            value = fetch[int(o)] if fetch else gains
            scores = np.where(gains > 0, value - cost * self.spends[ds], -np.inf)
            k = int(np.argmax(scores))  # of equal scores a place (listed first)
            if scores[k] > best_score:
                best, best_score = (int(gains[k]), [int(ds[k])]), float(scores[k])
        if horizon == 1:
            return self._plan(best[1], best[0], 1, evaluated, t0)
        costs = PlaceCosts(self, weight) if weight > 0 else None
        if costs is not None:  # horizon 2 scores single moves as it scores pairs
            best, best_score = (0, []), -np.inf
            for o in movable:
                ds, gains, _ = singles[int(o)]
                if not len(ds):
                    continue
                gains = np.where(self.dest.first_ok[ds], gains, -1)
                scores = np.where(gains > 0, costs.score(gains, costs.of(int(o)))
                                  - cost * self.spends[ds], -np.inf)
                k = int(np.argmax(scores))
                if scores[k] > best_score:
                    best, best_score = (int(gains[k]), [int(ds[k])]), float(scores[k])
        return self._best_pair(movable, singles, best, best_score, evaluated, t0, costs)

    @property
    def slot_cost(self) -> float:
        """What a remove costs a plan's score, in samples (``tray_slot_cost`` of them)."""
        return float(self.params.tray.tray_slot_cost) * self.k

    @property
    def spends(self) -> np.ndarray:
        """(n,) float: 1.0 for the destinations that spend what a tray slot is worth
        (``slot_cost`` of a plan's score): removes (the slot), and places in front of
        space not seen free (``Destinations.walls_hidden``: the grasp path to what may
        stand there). Of equal scores the remove, listed first, is taken: it walls
        nothing in; a place in front of no hidden space that reveals nearly as much is
        taken before a remove (the tray's few slots kept for what has no such place)."""
        if self._spends is None:
            walls = self.dest.walls_hidden
            self._spends = np.array([k == REMOVE for k in self.dest.kind], dtype=float)
            if walls is not None:
                self._spends = np.maximum(self._spends, walls.astype(float))
        return self._spends

    def _best_pair(self, movable: np.ndarray, singles: dict[int, Any],
                   best: tuple[int, list[int]], best_score: float, evaluated: int,
                   t0: float, costs: PlaceCosts | None = None) -> ShelfPlan:
        """Horizon 2 by branch and bound (see the module docstring): a pair's score is
        at most its bound (its samples revealed, less its tray costs; with ``costs``, a
        fetch to follow, less its places' costs too), so the pruning stays exact."""
        cost = self.slot_cost
        m = self.params.gain.min_visible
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
                    if b - cost * self.spends[ds1[j]] > best_score and first_ok[j]:
                        candidates.append((-int(b), o1, o2, j))
        candidates.sort()
        expanded = 0
        for neg_bound, o1, o2, j in candidates:
            if -neg_bound <= best_score:
                break
            ds1, gains1, _ = singles[o1]
            d1 = int(ds1[j])
            if -neg_bound - cost * self.spends[d1] <= best_score:
                continue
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
            value = total.astype(float) if costs is None else costs.score(
                total, costs.of(o1)[j] + costs.of(o2))
            scores = np.where(ok & (total > 0), value - cost * (
                self.spends[d1] + self.spends[ds2]), -np.inf)
            k = int(np.argmax(scores))  # of equal scores a place (listed before a remove)
            if scores[k] > best_score:
                best, best_score = (int(total[k]), [d1, int(ds2[k])]), float(scores[k])
        stats = {"bound_candidates": len(candidates), "expanded_first_moves": expanded}
        return self._plan(best[1], best[0], 2, evaluated, t0, stats)

    # ------------------------------------------------------------------ for exhaustive search

    def revealed_by(self, placed: Sequence[int], removed_bits: int) -> np.ndarray:
        """(k,) bool: samples in view once the objects ``removed_bits`` have left and the
        destinations ``placed`` are occupied (the definition the fast paths implement)."""
        ok = (self.msv & ~np.int64(removed_bits)) == 0
        for d in placed:
            ok &= ~self.dest.occ[self.sv, d]
        result: np.ndarray = ok.sum(axis=1) >= self.params.gain.min_visible
        return result



def search_exhaustive(problem: SearchProblem, horizon: int) -> ShelfPlan:
    """Every sequence of at most ``horizon`` moves, one by one (each object at most once):
    the reference for the fast searches, and the search for horizons of 3 and more."""
    t0 = time.perf_counter()
    p = problem
    if p.k == 0:
        return ShelfPlan((), 0.0, 0, 0, horizon, exhausted=True, reason=NOT_HERE)
    evaluated = 0
    best: tuple[int, int, tuple[int, ...]] = (0, 0, ())
    best_score = -np.inf  # best_plan's score: revealed less slot_cost per remove

    def valid_moves(placed: tuple[int, ...], removed: int) -> list[int]:
        out = []
        for o in range(p.n_items):
            if removed & int(p.bits[o]):
                continue
            keep = ~np.int64(removed)
            if (p.hidden_by[o] & keep) != 0 or (p.access_blockers[o] & keep) != 0:
                continue
            if any(p.dest.hides_face[d, o] or p.blocks_next(d, o) for d in placed):
                continue
            # Free tray slots: the tray's, less the removes so far, plus the replaces.
            slots = p.params.tray.tray_slots + sum(
                (p.dest.kind[q] == REPLACE) - (p.dest.kind[q] == REMOVE) for q in placed)
            for d in p.dest.of_object[o]:
                if p.dest.kind[d] == REMOVE:  # on the tray it is in nobody's way
                    if slots >= 1 and p.remove_path(int(d), placed) is not None:
                        out.append(int(d))
                    continue
                if all(p.compatible(q, np.array([d]))[0] for q in placed):
                    out.append(int(d))
        return out

    def recurse(placed: tuple[int, ...], removed: int, revealed: np.ndarray, depth: int) -> None:
        nonlocal best, best_score, evaluated
        for d in valid_moves(placed, removed):
            o = int(p.dest.obj[d])
            new_placed, new_removed = (*placed, d), removed | int(p.bits[o])
            now = revealed | p.revealed_by(new_placed, new_removed)
            evaluated += 1
            gain = int(now.sum())
            length = len(new_placed)
            score = gain - p.slot_cost * float(p.spends[list(new_placed)].sum())
            if gain > 0 and (score > best_score or (score == best_score and length < best[1])):
                best, best_score = (gain, length, new_placed), score
            if depth > 1:
                recurse(new_placed, new_removed, now, depth - 1)

    recurse((), 0, np.zeros(p.k, dtype=bool), horizon)
    if not valid_moves((), 0):
        return ShelfPlan((), 0.0, 0, p.k, horizon, exhausted=True, reason=NO_MOVES,
                         seconds=time.perf_counter() - t0)
    return p._plan(best[2], best[0], horizon, evaluated, t0)


