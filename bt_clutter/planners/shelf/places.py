"""Where a pick or a replace may put an object down (thesis 3.4.1 planning d): candidate
places anywhere on the shelf with the hand that makes them, and the hand's path to each
through known-free space. A mixin of :class:`~bt_clutter.planners.shelf.moves.MoveSampling`."""

from __future__ import annotations

import copy

import numpy as np

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief, VoxelBelief
from bt_clutter.domain.shelf import FrontHand
from bt_clutter.geometry.shelf import (
    OUTSIDE,
    FreeMap,
    across_width,
    arm_rects_many,
    grasp_rects,
    grasp_x,
)
from bt_clutter.geometry.shelf_moves import interior_bounds
from bt_clutter.planners.shelf.settings import SearchParams


class PlaceSampling:
    """Candidate places (the state it reads is what ``SearchProblem.__init__`` computes)."""

    belief: ShelfBelief
    params: SearchParams
    rng: np.random.Generator
    voxels: VoxelBelief
    free_map: FreeMap

    def _blockers(self, rects: np.ndarray, own: int) -> int:
        raise NotImplementedError  # MoveSampling's

    def _corridor_free(self, xg: np.ndarray, y: np.ndarray, hand: FrontHand,
                       carried: ObjectBox | None = None) -> np.ndarray:
        """(n,) bool: the hand's housing and wrist footprints reaching to grasps at
        ``(xg, y)`` (the part inside the shelf) lie in known-free columns, or (``carried``)
        where the object the hand carries stood: it has left when the hand places it, so
        a place behind its own spot is reached through it (in a front strip one box deep
        that spot otherwise walls off every place behind it)."""
        x0 = float(self.voxels.grid.lo[0])
        free_map = self.free_map if carried is None else self._vacated(carried)
        out = np.ones(len(xg), dtype=bool)
        for half, behind in ((hand.palm_half_width, hand.palm_behind),
                             (hand.wrist_half_width, hand.wrist_behind)):
            x1 = xg - behind
            rects = np.stack([np.full(len(xg), x0), y - half, x1, y + half], axis=1)
            inside = x1 > x0 + 1e-9
            out &= ~inside | free_map.free(rects)
        return out

    def _vacated(self, o: ObjectBox) -> FreeMap:
        """The free map with the columns of ``o``'s footprint (and the voxel rim perception
        leaves unknown around it) free: the map once ``o`` is lifted."""
        fm = self.free_map
        i0, j0 = np.floor((o.lo[:2] - fm.lo) / fm.size).astype(int) - 1
        i1, j1 = np.ceil((o.hi[:2] - fm.lo) / fm.size).astype(int) + 1
        column_free = fm.column_free.copy()
        column_free[max(i0, 0):max(i1, 0), max(j0, 0):max(j1, 0)] = True
        out = copy.copy(fm)
        out.column_free = column_free
        out.sat = np.zeros_like(fm.sat)
        out.sat[1:, 1:] = (~column_free).astype(np.int32).cumsum(0).cumsum(1)
        return out

    def _place_candidates(self, o: ObjectBox, hand: FrontHand) -> tuple[
            np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Candidate places of the box ``o`` anywhere on the shelf, put down by ``hand``:
        the boxes there (lo, hi), whether each is valid so far (free footprint, far enough,
        within reach, the hand through known-free space) and the footprints that must stay
        clear (n, 6, 4: the arm's last). None when the box does not fit on the shelf at all."""
        p = self.params
        blo, bhi = self.belief.box_lo, self.belief.box_hi
        x_out = p.hand.layout.front_x - OUTSIDE
        depth, width = o.hi[0] - o.lo[0], o.hi[1] - o.lo[1]
        n = p.placement.candidates_per_destination * p.placement.k_v
        x_hi = bhi[0] - depth / 2 - p.placement.clearance
        x_lo = blo[0] + depth / 2 + p.placement.clearance
        c = p.placement.clearance
        y_lo, y_hi = blo[1] + width / 2 + c, bhi[1] - width / 2 - c
        if x_hi <= x_lo or y_hi <= y_lo:
            return None
        cx = x_lo + self.rng.random(n) * (x_hi - x_lo)
        cy = y_lo + self.rng.random(n) * (y_hi - y_lo)
        shift = np.stack([cx - o.center[0], cy - o.center[1], np.zeros(n)], axis=1)
        dlo, dhi = o.lo[None] + shift, o.hi[None] + shift
        c = p.placement.clearance
        footprint = np.stack([dlo[:, 0] - c, dlo[:, 1] - c, dhi[:, 0] + c, dhi[:, 1] + c],
                             axis=1)
        ok = np.hypot(shift[:, 0], shift[:, 1]) >= p.placement.min_displacement
        ok &= self.free_map.free(footprint)
        xg = dlo[:, 0] + min(hand.grasp_depth, depth / 2.0)
        if p.hand.reach is not None:  # the place: the grasp pose at the destination
            ok &= p.hand.reach.reachable("grasp", xg, cy, hand.approach)
        # The hand placing it reaches through known-free space only: deep in the
        # shelf, a hand passing unseen space beside the destination would meet
        # what hides there (and the object placed there could wall it in).
        ok &= self._corridor_free(xg, cy, hand, carried=o if o.id >= 0 else None)
        span = hand.finger_half_span(width)
        z = np.zeros(n)
        r = np.stack([
            np.stack([z + x_out, dlo[:, 1], dhi[:, 0], dhi[:, 1]], 1),  # carried in
            np.stack([z + x_out, cy - span, xg + hand.finger_reach, cy + span], 1),
            np.stack([z + x_out, cy - hand.palm_half_width, xg - hand.palm_behind,
                      cy + hand.palm_half_width], 1),
            np.stack([z + x_out, cy - hand.wrist_half_width, xg - hand.wrist_behind,
                      cy + hand.wrist_half_width], 1),
            footprint,
            arm_rects_many(hand, p.hand.layout.front_x, xg, cy,
                           interior_bounds(p.hand.layout))], axis=1)
        return dlo, dhi, ok, r

    def _places_either_hand(self, o: ObjectBox, hand: FrontHand, i: int) -> tuple[
            np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """:meth:`_place_candidates` with the hand object ``i`` is picked with, then, where
        that is the level hand and the pitched one also reaches the object's grasp through
        a clear path, as many places the level hand does not reach, made pitched
        (move_path's choice: the level hand where it reaches every pose, else the pitched
        one): deep or outer places beyond the level hand's forearm stay open. Adds (n,) the
        hand of each candidate."""
        first = self._place_candidates(o, hand)
        p = self.params
        pitched, reach = p.hand.pitched, p.hand.reach
        if first is None or reach is None or hand is pitched or not (
                reach.reachable("grasp", grasp_x(o, pitched), float(o.center[1]),
                                pitched.approach)[0]) or self._blockers(grasp_rects(
                    pitched, p.hand.layout.front_x, grasp_x(o, pitched), float(o.center[1]),
                    across_width(pitched, o.lo, o.hi, None),
                    inside=interior_bounds(p.hand.layout)), i) != 0:
            return None if first is None else (*first, np.full(len(first[0]), hand.approach,
                                                                dtype=object))
        second = self._place_candidates(o, pitched)
        assert second is not None  # the same box fits where it fitted
        lo2 = second[0]
        level_reaches = reach.reachable("grasp", lo2[:, 0] + min(hand.grasp_depth, (
            o.hi[0] - o.lo[0]) / 2.0), (lo2[:, 1] + second[1][:, 1]) / 2.0, hand.approach)
        second = (second[0], second[1], second[2] & ~level_reaches, second[3])
        lo, hi, ok, r = (np.concatenate([a, b]) for a, b in zip(first, second, strict=True))
        hands = np.concatenate([np.full(len(first[0]), hand.approach, dtype=object),
                                np.full(len(second[0]), pitched.approach, dtype=object)])
        return lo, hi, ok, r, hands
