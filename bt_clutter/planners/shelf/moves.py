"""Movable objects and their moves (thesis 3.4.1 planning b and d): the hand's path to
each object, and the sampled destinations of picks, pushes, removes and replaces with
the checks that keep them valid (collisions, reach, the rules beyond the thesis)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief, VoxelBelief
from bt_clutter.domain.shelf import (
    ANGLED_HANDS,
    TARGET,
    FrontHand,
)
from bt_clutter.geometry.shelf import (
    OUTSIDE,
    FreeMap,
    across_width,
    box_rects,
    grasp_rects,
    grasp_x,
    push_front,
    push_pose,
    pusher_arm_rects,
    rects_overlap,
    segments_hit_boxes,
)
from bt_clutter.geometry.shelf_moves import MovePath, move_path, reaches
from bt_clutter.planners.shelf import keep_out
from bt_clutter.planners.shelf.places import PlaceSampling
from bt_clutter.planners.shelf.samples import footprint_overlap
from bt_clutter.planners.shelf.settings import (
    REMOVE,
    REPLACE,
    WALL,
    SearchParams,
    TrayItem,
)


@dataclass
class Destinations:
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
    approach: list[str]  # the hand the move is made with (move_path's choice)
    # (n, N) bool: the box there, grown by ``landing_margin``, meets object j's grasp
    # corridor: j may not be a plan's next move (the box lands and is perceived afresh)
    blocks_after: np.ndarray | None = None
    # (n,) bool: a place with space not seen free straight behind it (along the hand's
    # way in, across its width): it stands in the grasp path of whatever stands there,
    # also what is not seen yet
    walls_hidden: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.occ_f = self.occ.astype(np.float32)  # for sparse products



class MoveSampling(PlaceSampling):
    """The moves half of :class:`~bt_clutter.planners.shelf.problem.SearchProblem`: which
    objects can be moved and where to (planning b and d). A mixin: the state it reads
    is what ``SearchProblem.__init__`` computes, declared here for the type checker."""

    belief: ShelfBelief
    params: SearchParams
    rng: np.random.Generator
    eye: np.ndarray
    voxels: VoxelBelief
    objects: list[ObjectBox]
    tray_items: list[TrayItem]
    n_items: int
    lo: np.ndarray
    hi: np.ndarray
    bits: np.ndarray
    timings: dict[str, float]
    centers: np.ndarray
    face_points: list[np.ndarray]
    hidden_by: np.ndarray
    graspable: np.ndarray
    box_rects: np.ndarray
    walls: np.ndarray
    hands: list[FrontHand]
    access_rects: list[np.ndarray]
    access_blockers: np.ndarray
    refusal_owners: list[int]
    free_map: FreeMap
    dest: Destinations
    remove_paths: dict[tuple[int, tuple[int, ...]], MovePath | None]  # (object, occupied slots)

    def _face(self, o: ObjectBox) -> np.ndarray:
        """Points on the box's front face, inset by ``face_margin`` (tested for occlusion)."""
        m = self.params.hand.face_margin
        ys = np.linspace(o.lo[1] + m, o.hi[1] - m, 5) if o.hi[1] - o.lo[1] > 2 * m else [o.center[1]]
        zs = np.linspace(o.lo[2] + m, o.hi[2] - m, 5) if o.hi[2] - o.lo[2] > 2 * m else [o.center[2]]
        gy, gz = np.meshgrid(ys, zs, indexing="ij")
        return np.stack([np.full(gy.size, o.lo[0] - 1e-3), gy.ravel(), gz.ravel()], axis=1)

    def _hand_for(self, i: int, o: ObjectBox) -> FrontHand | None:
        """The level hand when the robot's reach model says it reaches object ``i``'s grasp
        (graspable) or a push pose on either of its sides, else the pitched hand when that
        does, else (the target only, seen whole: it is only removed, the angled hands' one
        move) the angled hand of its side when that reaches its grasp and fits it, else
        None. Without
        a reach model: the level hand."""
        p = self.params
        if p.hand.reach is None:
            return p.hand.level
        # The angled hands only once the target is seen whole: partly hidden, its box is
        # what the camera saw, and clearing what hides it (the wall case) comes first.
        angled = [h for h in ANGLED_HANDS if o.is_target and self.graspable[i]
                  and not self.hidden_by[i]
                  and across_width(h, o.lo, o.hi, TARGET.diagonal) <= h.max_grasp_width]
        for hand in (p.hand.level, p.hand.pitched, *angled):
            if self.graspable[i]:
                if p.hand.reach.reachable("grasp", grasp_x(o, hand), float(o.center[1]),
                                     hand.approach)[0]:
                    return hand
                continue
            poses = [push_pose(o.lo, o.hi, sign, hand, support_z=self.belief.support_z)
                     for sign in (1.0, -1.0)]
            if any(p.hand.reach.reachable("push", q.x_tip, q.y_start, hand.approach)[0]
                   for q in poses):
                return hand
        return None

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
        result: np.ndarray = ((hit.astype(np.int64) * self.bits[None, : len(self.objects)]).sum(axis=1)
                              | np.where(walls, WALL, 0))
        return result

    def _refused(self, i: int, kind: str) -> np.ndarray:
        """(r, 2) destination centres of the refused moves of ``kind`` of item ``i`` (an
        object, or a tray item for a replace): those whose source it stands on now."""
        out = [(np.asarray(m.dest_lo[:2]) + np.asarray(m.dest_hi[:2])) / 2.0
               for m, owner in zip(self.params.refusals.refused, self.refusal_owners, strict=True)
               if m.kind == kind and owner == i]
        return np.array(out).reshape(-1, 2)

    def _refusal_owners(self) -> list[int]:
        """Per refused move, the item standing where its source stood (-1: none)."""
        p = self.params
        n = len(self.objects)
        owners = []
        for m in p.refusals.refused:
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
                p.refusals.refused_source_width)
            match = (near <= p.refusals.refused_source_radius) | (
                as_wide & (overlap >= p.refusals.refused_source_overlap))
            if not match.any():
                owners.append(-1)
                continue
            # The most overlapping match (ties: the nearest centre).
            order = np.lexsort((near, -overlap))
            owners.append(int(next(j for j in order if match[j])))
        return owners

    def _sweeps_tray(self, rects: np.ndarray) -> np.ndarray:
        """(m,) bool: which places' hand footprints ``rects`` (m, k, 4; empty ones unused)
        come within ``tray_sweep_margin`` of the tray's footprint (in front of the shelf's
        -Y side): while it holds anything, the hand would sweep it."""
        t = self.params.tray.tray_layout
        tray = np.array([[t.center_x - t.half_x, t.center_y - t.half_y,
                          t.center_x + t.half_x, t.center_y + t.half_y]])
        real = (rects[..., 2] > rects[..., 0]) & (rects[..., 3] > rects[..., 1])
        near = rects_overlap(rects.reshape(-1, 4), tray,
                             self.params.tray.tray_sweep_margin).reshape(real.shape)
        return np.asarray((near & real).any(axis=1))

    def _crowds(self, lo: np.ndarray, hi: np.ndarray, own: int) -> np.ndarray:
        """(n,) bool: the boxes ``lo..hi`` come within ``object_clearance`` of another
        object's box (perception would merge the two)."""
        others = np.arange(len(self.objects)) != own
        if not others.any():
            return np.zeros(len(lo), dtype=bool)
        c = self.params.placement.place_clearance
        rects = box_rects(lo, hi) + np.array([[-c, -c, c, c]])
        return np.asarray(rects_overlap(rects, self.box_rects[others]).any(axis=1))

    def _spoils(self, lo: np.ndarray, hi: np.ndarray, own: int, every: bool = False) -> np.ndarray:
        """(n,) bool: the boxes ``lo..hi`` would hide part of, or stand in the grasp path
        of, another object that is movable now (``every``: or hidden or blocked now, but
        within the hand's reach: it would be walled in for when it is uncovered)."""
        return self._spoils_near(lo, hi, own, every)[0]

    def _spoils_near(self, lo: np.ndarray, hi: np.ndarray, own: int, every: bool = False,
                     path_margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_spoils`, and (n,) bool: the boxes come within ``path_margin`` of such
        a grasp path (all False without a margin)."""
        out = np.zeros(len(lo), dtype=bool)
        near = np.zeros(len(lo), dtype=bool)
        rects = box_rects(lo, hi)
        p = self.params
        margin = p.placement.sight_margin if every else 0.0

        def path(r: np.ndarray) -> None:
            nonlocal out, near
            out |= rects_overlap(rects, r).any(axis=1)
            if path_margin > 0:
                near |= rects_overlap(rects, r, path_margin).any(axis=1)

        for j in range(len(self.objects)):
            if j == own or j in p.placement.unprotected:
                continue
            if every:
                if self.access_blockers[j] & WALL:
                    continue
            elif self.hidden_by[j] != 0 or self.access_blockers[j] != 0:
                continue
            o = self.objects[j]
            face = keep_out.edge_face(o) if margin > 0 else self.face_points[j]
            out |= keep_out.hides(self.eye, face, lo, hi, margin)
            if len(self.access_rects[j]):
                path(self.access_rects[j])
            elif every and p.placement.keep_push_room and (
                    o.hi[2] - self.belief.support_z >= p.push.min_push_height):
                room = keep_out.push_room(o, self.hands[j], p.push.min_push, p.placement.clearance,
                                          self.belief.support_z, self.voxels.grid.size,
                                          self._push_with)
                out |= keep_out.spoils_push_room(self.eye, room, lo, hi, rects, margin)
        target = self.belief.target
        if target is not None and all(o.id != target.id for o in self.objects):
            # The target where it was seen: never hidden or walled in again (the grasp
            # path of either hand: the one fetching it is chosen later).
            out |= keep_out.hides(self.eye, keep_out.edge_face(target), lo, hi, margin)
            for hand in (self.params.hand.level, self.params.hand.pitched):
                path(grasp_rects(hand, self.params.hand.layout.front_x, grasp_x(target, hand),
                                 float(target.center[1]), target.width))
        return out, near

    def _push_with(self, o: ObjectBox, hand: FrontHand, sign: np.ndarray, dy: np.ndarray,
                   strip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pushes of ``o`` by ``dy`` (n,) with ``hand``: (n,) bool, the robot's reach model
        reaches where each starts and ends (all, without a model), and (n, 5, 4) the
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
        if p.hand.reach is not None:  # where the push starts and where it ends
            ok &= p.hand.reach.reachable("push", np.full(n, x_tip), y_hand, hand.approach)
            ok &= p.hand.reach.reachable("push", np.full(n, x_tip), y_hand + dy, hand.approach)
        z = np.zeros(n)
        x_out = p.hand.layout.front_x - OUTSIDE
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
            pusher_arm_rects(hand, p.hand.layout.front_x, x_tip, y_hand, y_hand + dy),
        ], axis=1)
        return ok, r

    def _reach_behind(self, lo: np.ndarray, hi: np.ndarray,
                      hands: Sequence[FrontHand]) -> np.ndarray:
        """(n,) bool: the hand reaches a grasp just behind the boxes ``lo..hi`` (the grasp
        target of an object standing right behind one, across its width and the open
        fingers' half span beyond): only then can a box stranded there wall anything in.
        Behind the second row of an outer column the robot reaches nothing, so a push
        against the wall there costs nothing (and often uncovers the corner)."""
        reach = self.params.hand.reach
        if reach is None:
            return np.ones(len(lo), dtype=bool)
        out = np.zeros(len(lo), dtype=bool)
        t = np.linspace(0.0, 1.0, 7)[None, :]
        for h in hands:
            m = h.max_opening / 2.0
            ys = (lo[:, 1:2] - m) + t * (hi[:, 1:2] - lo[:, 1:2] + 2 * m)  # (n, 7)
            x = np.repeat(hi[:, 0] + self.params.placement.clearance + h.grasp_depth, ys.shape[1])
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
        x_out = self.params.hand.layout.front_x - OUTSIDE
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
        if self.params.hand.reach is not None:
            ok &= self.params.hand.reach.reachable("push", np.full(n, x_tip), y_back, hand.approach)
        return ok

    def _sample_destinations(self) -> Destinations:
        p = self.params
        objs: list[int] = []
        kinds: list[str] = []
        los: list[np.ndarray] = []
        his: list[np.ndarray] = []
        rects: list[np.ndarray] = []
        approaches: list[str] = []
        blo, bhi = self.belief.box_lo, self.belief.box_hi

        def keep(i: int, o: ObjectBox, kind: str, dlo: np.ndarray, dhi: np.ndarray,
                 ok: np.ndarray, r: np.ndarray, hand: str | np.ndarray) -> None:
            """The first ``k_v`` candidates that pass the checks against other objects."""
            refused = self._refused(i, kind)
            if len(refused):
                centre = (dlo[:, :2] + dhi[:, :2]) / 2.0
                near = np.linalg.norm(centre[:, None] - refused[None], axis=2)
                ok = ok & (near > p.refusals.refused_radius).all(axis=1)
            cand = np.flatnonzero(ok)
            cand = cand[self._blockers_many(r[cand], i) == 0]
            places = kind in ("pick", REPLACE)
            # While the tray holds anything (the robot's record, whether or not a replace
            # may take it back now), no place whose hand would sweep it.
            if places and len(cand) and len(p.tray.tray_items) > int(kind == REPLACE):
                cand = cand[~self._sweeps_tray(r[cand])]
            if places and len(cand) and p.placement.place_clearance > p.placement.clearance:
                cand = cand[~self._crowds(dlo[cand], dhi[cand], i)]
            if p.placement.keep_others_movable and len(cand):
                # A place keeps landing_margin from the others' grasp paths where the
                # object has such places (a preference): the box lands a centimetre or
                # two off plan and is perceived afresh (a cylinder seen 4.6 cm deep came
                # back 6.5 cm deep), and places kept 1-5 mm clear of a second-row box's
                # pitched grasp path blocked it once landed (n7-d2-s15: the box hiding
                # the target was never movable again).
                spoils, near = self._spoils_near(
                    dlo[cand], dhi[cand], i, every=places and p.placement.keep_hidden_movable,
                    path_margin=p.placement.landing_margin if places else 0.0)
                cand = cand[~(spoils | near)] if (~(spoils | near)).any() else cand[~spoils]
            for k in cand[: p.placement.k_v]:
                objs.append(i)
                kinds.append(kind)
                approaches.append(str(hand if isinstance(hand, str) else hand[k]))
                los.append(dlo[k])
                his.append(dhi[k])
                rr = r[k]
                rects.append(rr[(rr[:, 2] > rr[:, 0]) & (rr[:, 3] > rr[:, 1])])

        # Removes while the tray has a free slot, or can have one (a replace first).
        can_remove = p.tray.tray_slots > 0 or bool(self.tray_items)
        for i, o in enumerate(self.objects):
            hand = self.hands[i]  # a move keeps the hand it picks the object with
            n = p.placement.candidates_per_destination * p.placement.k_v
            if self.graspable[i]:
                placed = self._places_either_hand(o, hand, i)
                if placed is None:
                    continue
                dlo, dhi, ok, r, place_hand = placed
                kind = "pick"
            elif o.hi[2] - self.belief.support_z >= p.push.min_push_height:
                mag = p.push.min_push + self.rng.random(n) * (p.push.max_push - p.push.min_push)
                sign = np.where(self.rng.random(n) < 0.5, -1.0, 1.0)
                dy = sign * mag
                dlo = o.lo[None] + np.stack([np.zeros(n), dy, np.zeros(n)], 1)
                dhi = o.hi[None] + np.stack([np.zeros(n), dy, np.zeros(n)], 1)
                c = p.placement.clearance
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
                hands = (hand,) if p.hand.reach is None else (p.hand.level, p.hand.pitched)
                taken = np.zeros(n, dtype=bool)
                r = np.zeros((n, 5, 4))
                push_hand = np.full(n, hand.approach, dtype=object)
                for h in hands:
                    reach_h, r_h = self._push_with(o, h, sign, dy, strip)
                    use = reach_h & ~taken
                    r[use] = r_h[use]
                    push_hand[use] = h.approach
                    taken |= use
                ok &= taken
                if p.push.keep_pushes_reversible:
                    back = ~self._reach_behind(dlo, dhi, hands)
                    for h in hands:  # with either hand
                        back |= self._push_back_fits(dlo, dhi, sign, h)
                    ok &= back
                kind = "push"
            else:
                continue
            if kind == "pick" and can_remove and not len(self._refused(i, REMOVE)):
                # Off the shelf to the tray (first: of equal scores, the move that walls
                # nothing in, not even what is still unseen; a remove spends a tray slot,
                # tray_slot_cost, so a place revealing as much in front of no hidden
                # space is taken instead: see SearchProblem.spends). The box stands on the tray,
                # outside every line of sight into the shelf, and hides or blocks nothing.
                # Its hand and slot are the primitive's (move_path): the level hand where
                # the reach model reaches the grasp and the slot, else the pitched one,
                # whose larger footprint must be clear too.
                now = self._tray_after(())
                # (With the tray full, a replace first frees one of its slots.)
                options = [now] if p.tray.tray_slots > 0 else [
                    tuple(q for q in now if q != item.slot) for item in self.tray_items]
                path = next((q for q in (self._remove_path(i, occ) for occ in options)
                             if q is not None), None)
                if path is not None:
                    tx, ty = p.tray.tray_layout.slot_xy(int(path.tray_slot or 0))
                    shift = np.array([tx - o.center[0], ty - o.center[1],
                                      p.tray.tray_layout.top_z - o.lo[2]])
                    objs.append(i)
                    kinds.append(REMOVE)
                    los.append(o.lo + shift)
                    his.append(o.hi + shift)
                    rects.append(path.rects)
                    approaches.append(path.approach)
            keep(i, o, kind, dlo, dhi, ok, r, place_hand if kind == "pick" else push_hand)
        # Replaces: a tray object placed like a pick, anywhere the hand puts it through
        # known-free space without hiding or walling in an object; with the level hand
        # where the reach model reaches its tray slot, else the pitched one (move_path's).
        n_obj = len(self.objects)
        for t, item in enumerate(self.tray_items):
            o = self.tray_box(item, on_support=True)
            tray_hand = self._tray_hand(item)
            if tray_hand is None:
                continue
            candidates = self._place_candidates(o, tray_hand)
            if candidates is not None:
                keep(n_obj + t, o, REPLACE, *candidates, tray_hand.approach)
        lo = np.array(los).reshape(-1, 3)
        hi = np.array(his).reshape(-1, 3)
        # What a box put there hides, as the camera sees it: within ``sight_margin`` of its
        # edges too (the strip a depth camera loses beside a foreground edge).
        occ = segments_hit_boxes(self.eye, self.centers,
                                 *keep_out.grown(lo, hi, p.placement.sight_margin))
        hides_face = np.zeros((len(lo), self.n_items), dtype=bool)
        blocks = np.zeros((len(lo), self.n_items), dtype=bool)
        after = np.zeros((len(lo), self.n_items), dtype=bool)
        g = p.placement.landing_margin
        removes = np.array([k == REMOVE for k in kinds], dtype=bool)
        if len(lo):
            drects = box_rects(lo, hi)
            for j in range(n_obj):
                hides_face[:, j] = segments_hit_boxes(self.eye, self.face_points[j], lo, hi).any(0)
                if len(self.access_rects[j]):
                    blocks[:, j] = rects_overlap(drects, self.access_rects[j]).any(axis=1)
                    after[:, j] = rects_overlap(drects, self.access_rects[j], g).any(axis=1)
            occ[:, removes] = False
            hides_face[removes] = False
            blocks[removes] = False
            after[removes] = False
        obj_arr = np.array(objs, dtype=np.int64)
        return Destinations(obj_arr, kinds, lo, hi, rects, occ, hides_face, blocks,
                             [np.flatnonzero(obj_arr == i) for i in range(self.n_items)],
                             self._first_ok(kinds), approaches, after,
                             # only read where a tray slot has a price (SearchProblem.spends)
                             self._walls_hidden(obj_arr, kinds, lo, hi)
                             if self.params.tray.tray_slot_cost > 0 else None)

    def _walls_hidden(self, objs: np.ndarray, kinds: Sequence[str], lo: np.ndarray,
                      hi: np.ndarray) -> np.ndarray:
        """(n,) bool: places (picks, replaces) with space not seen free straight behind
        them, across their width, to the back of the planning box (the spot the carried
        object leaves counts as free): in front of space still hidden, a place stands in
        the grasp path of whatever may stand there, seen or not. (n7-d2-s6: a front box
        placed in front of the spot it left walled in the can that stood hidden behind
        it, with the target behind that can; removed to the tray, it walls nothing in.)"""
        out = np.zeros(len(kinds), dtype=bool)
        back = float(self.belief.box_hi[0]) - 1e-6
        c = self.params.placement.clearance
        maps: dict[int, FreeMap] = {}
        for d, kind in enumerate(kinds):
            if kind not in ("pick", REPLACE) or hi[d, 0] + c >= back:
                continue
            i = int(objs[d])
            if i not in maps:
                maps[i] = (self._vacated(self.objects[i]) if i < len(self.objects)
                           else self.free_map)
            rect = np.array([[hi[d, 0] + c, lo[d, 1], back, hi[d, 1]]])
            out[d] = not bool(maps[i].free(rect)[0])
        return out

    def _tray_hand(self, item: TrayItem) -> FrontHand | None:
        """The hand a replace takes ``item`` off its tray slot with (move_path's choice: the
        level one where the reach model reaches the slot, else the pitched one)."""
        for hand in (self.params.hand.level, self.params.hand.pitched):
            if reaches(self.params.hand.reach, hand, [("tray", float(item.slot), item.size[0])]):
                return hand
        return None

    def _tray_after(self, placed: Sequence[int]) -> tuple[int, ...]:
        """The tray's occupied slots once the moves ``placed`` are made (the robot's record:
        what stands there now, plus each remove's slot, less each replace's)."""
        occupied = {item.slot for item in self.params.tray.tray_items}
        n = len(self.objects)
        for q in placed:
            kind = self.dest.kind[q]
            if kind == REMOVE:
                path = self._remove_path(int(self.dest.obj[q]), tuple(sorted(occupied)))
                if path is not None and path.tray_slot is not None:
                    occupied.add(path.tray_slot)
            elif kind == REPLACE:
                occupied.discard(self.tray_items[int(self.dest.obj[q]) - n].slot)
        return tuple(sorted(occupied))

    def _remove_path(self, i: int, occupied: tuple[int, ...]) -> MovePath | None:
        """Object ``i``'s remove with the tray's slots ``occupied``: the primitive's own
        :func:`~bt_clutter.geometry.shelf_moves.move_path` (hand, slot, footprints against
        every other perceived box), or None when the primitive would refuse it."""
        key = (i, occupied)
        cache = self.remove_paths
        if key not in cache:
            o = self.objects[i]
            others = [b for b in self.belief.perceived if b.id != o.id]
            path = move_path(REMOVE, o.lo, o.hi, self.belief.support_z,
                             np.array([b.lo for b in others]).reshape(-1, 3),
                             np.array([b.hi for b in others]).reshape(-1, 3),
                             tray_occupied=occupied, reach=self.params.hand.reach,
                             layout=self.params.hand.layout, tray=self.params.tray.tray_layout)
            cache[key] = path if path.ok else None
        result: MovePath | None = cache[key]
        return result

    def remove_path(self, d: int, placed: Sequence[int] = ()) -> MovePath | None:
        """Destination ``d`` (a remove) made after the moves ``placed``: its path, or None
        when the primitive would refuse it then (no usable slot a hand reaches clear)."""
        return self._remove_path(int(self.dest.obj[d]), self._tray_after(placed))

    def _first_ok(self, kinds: Sequence[str]) -> np.ndarray:
        """(n,) bool: the destination may be a plan's first move (a remove needs a free
        tray slot now; with the tray full only after a replace)."""
        return np.array([k != REMOVE or self.params.tray.tray_slots > 0 for k in kinds], dtype=bool)

    def tray_box(self, item: TrayItem, on_support: bool = False) -> ObjectBox:
        """The box of a tray object standing on its slot (what a replace takes back), or
        (``on_support``) at the slot's x, y but on the shelf's support, to place it from."""
        x, y = self.params.tray.tray_layout.slot_xy(item.slot)
        dx, dy, h = item.size
        z = self.belief.support_z if on_support else self.params.tray.tray_layout.top_z
        lo, hi = np.array([x - dx / 2, y - dy / 2, z]), np.array([x + dx / 2, y + dy / 2, z + h])
        return ObjectBox(-1 - item.slot, lo, hi, lo, hi, np.zeros(3), 0)

    # ------------------------------------------------------------------ feasibility

