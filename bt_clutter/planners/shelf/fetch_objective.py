"""The search's objective when a fetch follows it: samples revealed *with their grasp path clear*.

The thesis' search scores a move by the target-pose samples it reveals. When the
target is to be fetched once seen (``trees/fetch.yaml``), a move that reveals the
target but leaves the object it moved (or another) in the front hand's path to it
costs a clearing move after "found": a sideways push of a blocker in front of the
target reveals it and still stands in the 21 cm housing's path. With
``fetch_weight`` w > 0 a revealed sample counts ``1 + w`` when, after the move, the
hand's path to it (fingers, housing and wrist footprints,
:func:`~bt_clutter.geometry.shelf.grasp_rects`, the level hand where the reach model
says it reaches the sample's grasp, else the pitched one) meets no box: neither an
object left where it stands nor the moved one at its destination (a push counted
:data:`PUSH_SHORTFALL` short: pushes land short), nor the shelf's walls. So of two
moves revealing about as much, the one that also clears the way wins (lifting the
blocker out rather than pushing it aside). A place also counts against it, ``w`` each, the
samples still hidden whose path the moved box now stands in (it did not at its source):
the target may be there, and the box would have to move again (a place in front of the
next row is a common one). Each sample thus counts a clearing move saved or caused.

Horizon 1 is scored this way; a move revealing less than ``min_gain`` of the samples
is not preferred over one that reveals that much (the adaptive planner would raise
the horizon instead). At horizon 2 (:class:`PlaceCosts`) a pair, and a single move, scores
its samples revealed less ``w`` for each sample whose path a placed box newly stands in;
the branch and bound's bound (samples revealed) still bounds that, so it stays exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from bt_clutter.domain.shelf import TARGET
from bt_clutter.geometry.shelf import box_rects, grasp_rects, rects_overlap
from bt_clutter.geometry.shelf_moves import interior_bounds
from bt_clutter.planners.shelf.settings import REMOVE, WALL

if TYPE_CHECKING:
    from bt_clutter.planners.shelf.problem import SearchProblem

# Pushes land up to this much (m) short of their plan: the hand starts beside the box as
# perceived (wider than the object under depth noise), and the box turns as it is met
# (2-5 cm short, 4 pushes of the fetch experiment; 5 cm in n3-d1-s0).
PUSH_SHORTFALL = 0.03
PUSH = "push"  # a move's kind (moves.py's)
# A move revealing anything scores at least this fraction of what it reveals, however many
# hidden samples' paths it blocks: it stays a move worth planning.
SCORE_FLOOR = 1e-3
# Samples whose grasp (x, y, extent across the fingers) rounds to the same cell of this
# size (m) share one grasp path: a few hundred paths instead of k_t.
PATH_CELL = 0.01


@dataclass(frozen=True)
class SamplePaths:
    """The hand's paths to the target samples, grouped: ``group[s]`` is sample ``s``'s
    path, ``rects`` its footprints (r, 4) with ``owner`` their path, ``blockers`` each
    path's bit set of the boxes standing in it now (:data:`WALL`: the shelf's walls, or no
    hand reaches that grasp)."""

    group: np.ndarray
    rects: np.ndarray
    owner: np.ndarray
    blockers: np.ndarray

    @classmethod
    def of(cls, problem: SearchProblem) -> SamplePaths:
        """The paths of ``problem``'s target samples (their poses ``(x, y, yaw)``)."""
        poses = problem.poses.reshape(-1, 3)
        sx, sy = TARGET.size[0], TARGET.size[1]
        c, s = np.abs(np.cos(poses[:, 2])), np.abs(np.sin(poses[:, 2]))
        half_x, half_y = (c * sx + s * sy) / 2.0, (s * sx + c * sy) / 2.0
        keys = np.round(np.stack([poses[:, 0] - half_x, poses[:, 1], 2 * half_y], axis=1)
                        / PATH_CELL).astype(np.int64)
        unique, group = np.unique(keys, axis=0, return_inverse=True)
        hand_settings = problem.params.hand
        layout, reach = hand_settings.layout, hand_settings.reach
        inside = interior_bounds(layout)
        rects: list[np.ndarray] = []
        owner: list[int] = []
        unreached = np.zeros(len(unique), dtype=bool)
        for g, (front, y, width) in enumerate(unique * PATH_CELL):
            depth = min(sx, sy)
            hand = hand_settings.level
            for option in (hand_settings.level, hand_settings.pitched):
                hand = option
                xg = float(front + min(option.grasp_depth, depth / 2.0))
                if reach is None or reach.reachable("grasp", xg, float(y), option.approach)[0]:
                    break
            else:
                unreached[g] = True
            xg = float(front + min(hand.grasp_depth, depth / 2.0))
            r = grasp_rects(hand, layout.front_x, xg, float(y), float(width), inside=inside)
            rects.append(r)
            owner += [g] * len(r)
        flat = np.vstack(rects) if rects else np.zeros((0, 4))
        own = np.asarray(owner, dtype=np.int64)
        n = len(problem.objects)
        blockers = np.where(unreached, WALL, 0).astype(np.int64)
        walls = rects_overlap(flat, problem.walls).any(axis=1) if len(flat) else (
            np.zeros(0, dtype=bool))
        np.bitwise_or.at(blockers, own[walls], WALL)
        if n:
            hit = rects_overlap(flat, problem.box_rects)  # (r, n)
            bits = (hit.astype(np.int64) * problem.bits[None, :n]).astype(np.int64)
            for k in range(n):
                np.bitwise_or.at(blockers, own, bits[:, k])
        return cls(group.ravel(), flat, own, blockers)

    def clear_after(self, problem: SearchProblem, o: int, ds: np.ndarray) -> np.ndarray:
        """(k, len(ds)) bool: sample ``s``'s path meets no box once object ``o`` has moved
        to destination ``ds[j]`` (a remove's object is on the tray; a push's box counted
        where it lands :data:`PUSH_SHORTFALL` short)."""
        return self.after_move(problem, o, ds)[0]

    def after_move(self, problem: SearchProblem, o: int,
                   ds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k, len(ds)) bool twice, once object ``o`` has moved to destination ``ds[j]``:
        sample ``s``'s path meets no box (:meth:`clear_after`), and the moved box now
        stands in sample ``s``'s path where at its source it did not."""
        dest = problem.dest
        own = np.int64(problem.bits[o])
        free_now = (self.blockers & ~own) == 0  # (G,)
        was_in = (self.blockers & own) != 0
        paths = len(self.blockers)
        hit = np.zeros((paths, len(ds)), dtype=bool)
        placed = np.array([dest.kind[d] != REMOVE for d in ds], dtype=bool)
        if placed.any() and len(self.rects):
            d_idx = np.asarray(ds)[placed]
            r = box_rects(dest.lo[d_idx], dest.hi[d_idx])
            if o < len(problem.objects):
                src = problem.box_rects[o]
                shortfall = np.array([PUSH_SHORTFALL if dest.kind[d] == PUSH else 0.0
                                      for d in d_idx])
                toward = np.sign(((src[1] + src[3]) - (r[:, 1] + r[:, 3])) / 2.0)
                r = r.copy()
                r[:, 1] = np.where(toward < 0, r[:, 1] - shortfall, r[:, 1])
                r[:, 3] = np.where(toward > 0, r[:, 3] + shortfall, r[:, 3])
            meets = rects_overlap(self.rects, r)  # (rects, placed)
            per_path = np.zeros((paths, len(d_idx)), dtype=bool)
            np.logical_or.at(per_path, self.owner, meets)
            hit[:, placed] = per_path
        clear: np.ndarray = free_now[:, None] & ~hit
        newly: np.ndarray = hit & ~was_in[:, None]
        return clear[self.group], newly[self.group]


def fetch_scores(problem: SearchProblem, singles: dict[int, tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]],
                 weight: float) -> dict[int, np.ndarray]:
    """Per movable object, its destinations' scores: samples revealed, each also counting
    ``weight`` when its grasp path is clear after the move (:class:`SamplePaths`), less
    ``weight`` for each sample still hidden whose path the moved box now stands in; a move
    revealing less than ``min_gain`` of the samples scores its plain count while another
    reveals that much (it is not preferred over one worth a move). ``singles``:
    :meth:`SearchProblem._single` per object (destinations, counts, revealed matrix)."""
    paths = SamplePaths.of(problem)
    best = max((int(g.max()) for _, g, _ in singles.values() if len(g)), default=0)
    floor = min(best, int(np.ceil(problem.params.gain.min_gain * problem.k)))
    out = {}
    for o, (ds, gains, full) in singles.items():
        if len(ds) == 0:
            out[o] = gains.astype(float)
            continue
        clear, newly = paths.after_move(problem, o, ds)
        # Each sample counts a clearing move saved (revealed, its path clear) or caused
        # (still hidden, the moved box now in its path), ``weight`` each.
        score = gains + weight * ((full & clear).sum(axis=0) - (~full & newly).sum(axis=0))
        score = np.where(gains > 0, np.maximum(score, SCORE_FLOOR * gains), score)
        out[o] = np.where(gains >= floor, score, gains).astype(float)
    return out


class PlaceCosts:
    """Horizon 2's fetch term: per object, each destination's count of samples whose grasp
    path the box placed there newly stands in (every sample: a revealed one's path then
    needs a clearing move too), computed once per object. A pair (and, at horizon 2, a
    single move) scores its samples revealed less ``weight`` times its places' counts."""

    def __init__(self, problem: SearchProblem, weight: float) -> None:
        self.problem = problem
        self.weight = weight
        self.paths = SamplePaths.of(problem)
        self._costs: dict[int, np.ndarray] = {}

    def of(self, o: int) -> np.ndarray:
        """(len(dest.of_object[o]),) float: ``weight`` times the samples each place's box
        newly stands in the path of."""
        if o not in self._costs:
            ds = self.problem.dest.of_object[o]
            newly = self.paths.after_move(self.problem, o, ds)[1] if len(ds) else (
                np.zeros((self.problem.k, 0), dtype=bool))
            self._costs[o] = self.weight * newly.sum(axis=0).astype(float)
        return self._costs[o]

    def score(self, revealed: np.ndarray, cost: np.ndarray) -> np.ndarray:
        """Samples revealed less the cost, at least :data:`SCORE_FLOOR` of what is revealed
        (a move revealing anything stays worth planning)."""
        score = revealed - cost
        out: np.ndarray = np.where(revealed > 0, np.maximum(score, SCORE_FLOOR * revealed),
                                   score)
        return out
