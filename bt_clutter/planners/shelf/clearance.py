"""Clear the seen target's grasp path: the search planner's moves with another objective.

Once perception sees the target, fetching it needs the front hand's path to it
(fingers, housing and wrist footprints, as the planner checks every grasp) free
of other boxes. :func:`plan_clearance` builds the search's
:class:`~bt_clutter.planners.shelf.SearchProblem` on the belief with the target
as one more box (so no destination is sampled on it, into its grasp path, or
hiding it: the planner's own placement rules), then scores each valid move of
an object in the way by the objective **"the target's grasp path is clear"**:
the fewest objects left in the path after the move; then the fewest of the
others still in it walled in (the place stands in their grasp path or hides
them: they are the next to move); then the least way the moved object still
has to go sideways to leave the path (:func:`escape`: a wide object pushed part
of the way towards the open side is progress, the next step pushes it further;
towards a wall with no room beyond the path it is none); a remove to the tray first; then the place
farthest across from the target (out of the way of what is cleared next). A
push counts where it lands :data:`PUSH_SHORTFALL` short of its plan (pushes
land short), so it clears the path only with that to spare. A push against a
side wall (which the hand could not push back, and which walls the object in
where no further push fits) only when it leaves fewer objects in the path than
every other move. An object in the way that cannot be moved now (itself hidden
or blocked) makes what hides or blocks it the next thing to clear, one level at
a time. The target itself is never moved by this plan. While the tray holds
something, no place whose hand sweeps ``avoid`` (the tray's footprint, by
the shelf's -Y front corner) is taken.

When the best move leaves objects in the path, places that wall in an object
out of the target's path come next (the search's rule keeps every object
movable; the fetch never moves those again), from twice the candidates, taken
when they leave fewer objects in the path.

When no single move clears the path (the object in it cannot go far enough: a
third object stands where it would have to go), the plan looks **two moves
ahead**: for each valid move of a third object (one out of the target's path:
a remove to the tray, else its places farthest from the target), it predicts
the belief after that move (:func:`predicted_belief`: the object at its
destination, the space it filled and the shadow only it cast seen free) and plans the clearing move there;
the third object's move is taken when the pair leaves fewer objects in the path
than any single move (or as many, with clearly less way to go out of it), so that
the next step, observing afresh, makes the clearing move (when no third object moves
by the search's placement rules, by those that may wall in another). Only then, as before,
a push against a side wall; and when nothing at all moves, places that may wall
another object in (never the target), from twice the candidates.

    plan = plan_clearance(belief, SearchParams.of(k_t=200), rng)
    plan.moves        # () once the path is clear (plan.gain == 1.0)

A target out of reach as perceived (its path meets the shelf's walls, or neither
hand reaches its grasp) is final only when the camera sees it whole: while
something hides part of it, its box is what the camera saw, and that something
is cleared first (with whatever stands in its path); seen narrower across than
the known target (:func:`seen_in_part`, a sliver past a box's edge that no box
hides by the planner's line-of-sight test), what stands in its path is cleared
first.

``gain`` is the fraction of the objects in the target's path now that the plan
takes out of it; ``exhausted`` with a reason when nothing can clear it
(``target not seen``, ``target out of reach``, ``no valid moves``).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from bt_clutter.beliefs.shelf import Move, ObjectBox, ShelfBelief, VoxelBelief
from bt_clutter.domain.shelf import TARGET
from bt_clutter.geometry.shelf import rects_overlap, segments_hit_boxes
from bt_clutter.geometry.shelf_moves import interior_bounds
from bt_clutter.planners.shelf.problem import SearchProblem
from bt_clutter.planners.shelf.settings import NO_MOVES, REMOVE, WALL, SearchParams, ShelfPlan

NOT_SEEN = "target not seen"
OUT_OF_REACH = "target out of reach"
# Target-pose samples the problem draws: unused by this objective, kept few for speed.
CLEARANCE_SAMPLES = 200
# Two moves ahead: per third object, its remove and this many of its other destinations
# (those farthest from the target) are tried as the first move (each a problem build).
AHEAD_DESTINATIONS = 3
# A pair leaving as many objects in the path wins only when the one left there has this
# much less (m) still to go sideways to leave it (:func:`escape`): a third object is not
# moved for a sliver.
AHEAD_ESCAPE_MARGIN = 0.02
# Escape (m) of a box that cannot leave the path sideways (no room between it and a wall):
# more than any real one, its area in the path (m^2) added to order such boxes.
NO_ESCAPE = 1.0
# (objects left in the path, others walled in, escape left, 0 for a remove, -distance
# across from the target (cm), destination)
# Pushes land up to this much (m) short of their plan: the hand starts beside the box as
# perceived (wider than the object under depth noise), and the box turns as it is met
# (2-5 cm short, 4 pushes of the fetch experiment). A push clears the path only with this to spare.
PUSH_SHORTFALL = 0.03
PUSH = "push"  # a move's kind (moves.py's)
# A target's perceived footprint this much narrower than its known side (m) is a part of it.
PART_TOLERANCE = 0.012
NOWHERE = np.zeros((0, 4))  # no footprint to avoid
Key = tuple[int, int, float, int, float, int]


def _bits(mask: int, n: int) -> list[int]:
    return [i for i in range(n) if mask >> i & 1]


def target_blockers(problem: SearchProblem) -> int:
    """Bit set of the objects in the target's grasp path (the target is the last object);
    :data:`WALL` set when its path reaches into the shelf's walls (beyond the hand)."""
    return int(problem.access_blockers[len(problem.objects) - 1])


def clearance_problem(belief: ShelfBelief, params: SearchParams,
                      rng: np.random.Generator) -> SearchProblem:
    """The search problem on the belief with the seen target as its last object."""
    assert belief.target is not None
    with_target = dataclasses.replace(belief, objects=[*belief.objects, belief.target])
    return SearchProblem.build(with_target, params.updated(k_t=CLEARANCE_SAMPLES), rng)


def _overlap(rects: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Area (m^2) where the footprint ``lo..hi`` meets the rectangles ``rects`` (r, 4)."""
    if len(rects) == 0:
        return 0.0
    dx = np.minimum(rects[:, 2], hi[0]) - np.maximum(rects[:, 0], lo[0])
    dy = np.minimum(rects[:, 3], hi[1]) - np.maximum(rects[:, 1], lo[1])
    return float((np.clip(dx, 0, None) * np.clip(dy, 0, None)).sum())


def escape(rects: np.ndarray, lo: np.ndarray, hi: np.ndarray,
           inside: tuple[float, float]) -> float:
    """How far (m) the footprint ``lo..hi`` must still move sideways to leave the path
    ``rects`` (0: out of it already): to the nearer side of the path's band at its depth
    that has room for it before the shelf's side wall (``inside``: the interior's y
    bounds). A wide object pushed part of the way towards the open side is progress even
    while all of it is still in the path (its area there is the same); towards a wall with
    no room beyond the path it is none. :data:`NO_ESCAPE` plus its area in the path when
    neither side has room."""
    if len(rects) == 0:
        return 0.0
    across = (rects[:, 0] < hi[0]) & (rects[:, 2] > lo[0])
    meets = across & (rects[:, 1] < hi[1]) & (rects[:, 3] > lo[1])
    if not meets.any():
        return 0.0
    band_lo, band_hi = float(rects[across, 1].min()), float(rects[across, 3].max())
    width = float(hi[1] - lo[1])
    ways = [float(hi[1]) - band_lo] if band_lo - width >= inside[0] else []
    if band_hi + width <= inside[1]:
        ways.append(band_hi - float(lo[1]))
    return min(ways) if ways else NO_ESCAPE + _overlap(rects, lo, hi)


def _best_move(problem: SearchProblem, blockers: int,
               avoid: np.ndarray = NOWHERE) -> tuple[Key, int] | None:
    """The move of ``blockers`` (or of what hides or blocks them) that leaves the fewest
    objects in the target's path, then walls in the fewest of the others still in it
    (stands in their grasp path or hides them, or, for one too wide to grasp, stands in
    its band of x, where it can only be pushed: they are the next to move), then the least
    way the moved one still has to go sideways out of the path (:func:`escape`), a
    remove first, then the place farthest across from the target (out of
    the way of what is cleared next); never a place whose hand footprints meet
    ``avoid`` (:func:`sweeps`); None when none helps."""
    n = len(problem.objects)
    t = n - 1
    path = problem.access_rects[t]
    movable = problem.movable_now()
    movable[t] = False
    target_y = float(problem.objects[t].center[1])
    c = problem.params.placement.clearance
    inside = interior_bounds(problem.params.hand.layout)[:2]
    # What to clear: the objects in the path, or (none of them movable now) what hides or
    # blocks them, one level further each time.
    wanted, seen = blockers, 0
    while wanted and not any(movable[i] for i in _bits(wanted, t)):
        seen |= wanted
        nxt = 0
        for i in _bits(wanted, t):
            nxt |= int(problem.hidden_by[i]) | int(problem.access_blockers[i])
        wanted = nxt & ~int(WALL) & ~seen & ~(1 << t)
    best: tuple[Key, int] | None = None
    for i in _bits(wanted, t):
        if not movable[i]:
            continue
        in_path_now = bool(blockers >> i & 1)
        now = escape(path, problem.lo[i], problem.hi[i], inside)
        others = _bits(blockers & ~(1 << i), t)
        # Too wide to grasp, the others in the path move only sideways, in their band of x:
        # a place in that band walls them in too.
        lanes = [(problem.lo[j][0] - c, problem.hi[j][0] + c) for j in others
                 if not problem.graspable[j]]
        for d in problem.dest.of_object[i]:
            d = int(d)
            if (not problem.dest.first_ok[d] or problem.dest.hides_face[d, t]
                    or sweeps(problem, d, avoid)):
                continue
            lo, hi = _landing(problem, i, d)
            left_to_go = escape(path, lo, hi, inside)
            still = bool(problem.dest.blocks_access[d, t]) or left_to_go > 0.0
            if still and (not in_path_now or left_to_go >= now - 1e-6):
                continue  # puts it into the path, or no nearer out of it
            left = len(others) + int(still)
            walls = sum(1 for j in others
                        if problem.dest.hides_face[d, j] or problem.blocks_next(d, j))
            walls += sum(1 for x0, x1 in lanes if lo[0] < x1 and hi[0] > x0)
            across = abs((float(problem.dest.lo[d][1]) + float(problem.dest.hi[d][1])) / 2.0
                         - target_y)
            key = (left, walls, left_to_go, 0 if problem.dest.kind[d] == REMOVE else 1,
                   -round(across, 2), d)
            if best is None or key < best[0]:
                best = (key, d)
    return best


def plan_clearance(belief: ShelfBelief, params: SearchParams, rng: np.random.Generator,
                   avoid: np.ndarray = NOWHERE) -> ShelfPlan:
    """One move that clears the target's grasp path most (see the module docstring). With
    ``keep_pushes_reversible``, a push against a side wall is the last resort: taken only
    when it leaves fewer objects in the path than any other move (not for a part of the
    way out: the object would stand walled in where no further push fits)."""
    t0 = time.perf_counter()
    if belief.target is None:
        return ShelfPlan((), 0.0, 0, 0, 1, exhausted=True, reason=NOT_SEEN)
    problem = clearance_problem(belief, params, rng)
    t = len(problem.objects) - 1
    blockers = target_blockers(problem)

    def done(moves: tuple[Move, ...], gain: float, reason: str = "") -> ShelfPlan:
        return ShelfPlan(moves, gain, 0, 0, 1, exhausted=bool(reason), reason=reason,
                         seconds=time.perf_counter() - t0, stats=dict(problem.timings))

    if blockers & int(WALL):
        # Out of reach as perceived: final when the target is seen whole; partly hidden, its
        # box is what the camera saw of it (perception deepens a sliver behind what it
        # saw), so clear what hides it, and what stands in its path, to see it whole.
        # Seen in part without a box hiding it (a sliver past a box's edge), or placed to a
        # few cm only (measured in colour alone, or remembered from such a frame): what
        # stands in its path is what to clear first.
        hidden = int(problem.hidden_by[t])
        if not hidden and (seen_in_part(belief.target) or belief.target_colour_only):
            hidden = blockers & ~int(WALL)
        if not hidden:
            return done((), 0.0, OUT_OF_REACH)
        blockers = (blockers & ~int(WALL)) | hidden
    in_path = _bits(blockers, t)
    if not in_path:
        return done((), 1.0)
    best = _best_move(problem, blockers, avoid)
    chosen = problem
    walling: SearchProblem | None = None
    if (best is None or best[0][0] > 0) and params.placement.keep_others_movable:
        # Places that wall in an object out of the target's path cost the fetch nothing (it
        # is never moved again): taken when they leave fewer objects in the path, before a
        # move that clears only part of it (and needs another move after it).
        loose = params.updated(
            keep_others_movable=False,
            candidates_per_destination=2 * params.placement.candidates_per_destination)
        walling = clearance_problem(belief, loose, rng)
        alt = _best_move(walling, blockers, avoid)
        if alt is not None and (best is None or alt[0][0] < best[0][0]):
            best, chosen = alt, walling
    if best is None or best[0][0] > 0:
        first = problem
        ahead = _two_ahead(belief, problem, params, rng, blockers, avoid)
        if ahead is None and walling is not None:
            # No third object moves by the search's rules: where it may wall in another.
            first, ahead = walling, _two_ahead(belief, walling, params, rng, blockers, avoid)
        if ahead is not None and _pair_wins(ahead[0], None if best is None else best[0]):
            gain = (len(in_path) - ahead[0][0]) / len(in_path) / 2.0  # half of it: one of two
            return done((first.move(ahead[1]),), gain)
    if params.push.keep_pushes_reversible and (best is None or best[0][0] > 0):
        bold = clearance_problem(belief, params.updated(keep_pushes_reversible=False), rng)
        alt = _best_move(bold, blockers, avoid)
        if alt is not None and (best is None or alt[0][0] < best[0][0]):
            best, chosen = alt, bold
    if best is None and params.placement.keep_others_movable:
        # Last: places that may wall another object in (the target never: no place goes
        # into its path or hides it), from more candidates (valid places are rare there).
        loose = params.updated(
            keep_pushes_reversible=False, keep_others_movable=False,
            candidates_per_destination=2 * params.placement.candidates_per_destination)
        relaxed = clearance_problem(belief, loose, rng)
        best, chosen = _best_move(relaxed, blockers, avoid), relaxed
    if best is None:
        names = ", ".join(f"object {problem.objects[i].id}" for i in in_path)
        return done((), 0.0, f"{NO_MOVES}: nothing moves {names} out of the target's path")
    cleared = len(in_path) - best[0][0]
    return done((chosen.move(best[1]),), cleared / len(in_path))


def _landing(problem: SearchProblem, i: int, d: int) -> tuple[np.ndarray, np.ndarray]:
    """Where move ``d`` of object ``i`` is counted to leave it: a push
    :data:`PUSH_SHORTFALL` short of its plan (at most half of it), a pick where planned."""
    lo, hi = problem.dest.lo[d], problem.dest.hi[d]
    if problem.dest.kind[d] != PUSH:
        return lo, hi
    dy = float(lo[1] - problem.lo[i][1])
    back = np.array([0.0, -np.sign(dy) * min(PUSH_SHORTFALL, abs(dy) / 2.0), 0.0])
    return lo + back, hi + back


def sweeps(problem: SearchProblem, d: int, avoid: np.ndarray) -> bool:
    """Whether the hand placing move ``d``'s object (a pick's: its footprints, from in
    front of the shelf) meets the rectangles ``avoid``. A remove's own path goes to the
    tray; the edge-on hand of a push is 10 cm across, and it pulls out where it started."""
    if len(avoid) == 0 or problem.dest.kind[d] in (REMOVE, PUSH):
        return False
    return bool(rects_overlap(problem.dest.rects[d], avoid).any())


def seen_in_part(target: ObjectBox) -> bool:
    """Whether the target's perceived box is narrower across (in y) than the known
    target's narrower side (:data:`~bt_clutter.domain.shelf.TARGET`: turned any way about
    the vertical, it spans at least that) by more than :data:`PART_TOLERANCE`: the camera
    saw only part of it. (Its depth in x is no sign: perception deepens a thin box.)"""
    side = min(TARGET.size[0], TARGET.size[1]) - PART_TOLERANCE
    return bool(target.hi[1] - target.lo[1] < side)


def _pair_wins(pair: Key, single: Key | None) -> bool:
    """A third object's move first: when the pair leaves fewer objects in the path than
    the best single move, or as many with clearly less way to go out of it (by
    :data:`AHEAD_ESCAPE_MARGIN`)."""
    if single is None:
        return True
    return pair[0] < single[0] or (pair[0] == single[0]
                                   and pair[2] < single[2] - AHEAD_ESCAPE_MARGIN)


def predicted_belief(belief: ShelfBelief, problem: SearchProblem, d: int) -> ShelfBelief:
    """The belief the planner predicts after move ``d`` of ``problem`` (built by
    :func:`clearance_problem` on ``belief``): the object at its destination (gone from the
    shelf for a remove); the space its box filled, and the hidden space only it hid from
    the camera (a voxel around it too), seen free (optimistic about that shadow: the next observation shows what
    is there, and the next step plans on that); the destination occupied."""
    i = int(problem.dest.obj[d])
    moved = problem.objects[i]
    removes = problem.dest.kind[d] == REMOVE
    new_lo, new_hi = problem.dest.lo[d], problem.dest.hi[d]
    objects: list[ObjectBox] = []
    for o in belief.objects:
        if o.id != moved.id:
            objects.append(o)
        elif not removes:
            shift = new_lo - o.lo
            objects.append(dataclasses.replace(o, lo=new_lo.copy(), hi=new_hi.copy(),
                                               measured_lo=o.measured_lo + shift,
                                               measured_hi=o.measured_hi + shift))
    voxels = belief.voxels
    assert voxels is not None
    grid = voxels.grid
    # One voxel around the box: its surface's carving margin was hidden by it too.
    grow = np.array([grid.size, grid.size, 0.0])
    was = grid.in_boxes(moved.lo - grow, moved.hi + grow)
    occupied = voxels.occupied & ~was
    if not removes:
        occupied = occupied | grid.in_boxes(new_lo, new_hi)
    unseen = np.flatnonzero(~voxels.seen_free & ~occupied)
    if len(unseen):
        pts = grid.centers()[unseen]
        eye = np.asarray(belief.camera_eye, dtype=float)
        by_moved = segments_hit_boxes(eye, pts, (moved.lo - grow)[None],
                                      (moved.hi + grow)[None]).any(axis=1)
        rest = [*objects, *([belief.target] if belief.target is not None else [])]
        if rest:
            lo = np.array([o.lo for o in rest])
            hi = np.array([o.hi for o in rest])
            by_moved &= ~segments_hit_boxes(eye, pts, lo, hi).any(axis=1)
        was[unseen[by_moved]] = True
    return dataclasses.replace(belief, objects=objects, voxels=VoxelBelief(
        grid, voxels.seen_free | (was & ~occupied), occupied))


def _first_moves(problem: SearchProblem, blockers: int, avoid: np.ndarray) -> list[int]:
    """The third objects' moves tried first: per object movable now and out of the
    target's path, its remove and the :data:`AHEAD_DESTINATIONS` places farthest from
    the target, none into the target's path or hiding it."""
    t = len(problem.objects) - 1
    movable = problem.movable_now()
    target_y = float(problem.objects[t].center[1])
    out: list[int] = []
    for j in range(t):
        if not movable[j] or blockers >> j & 1:
            continue
        ok = [int(d) for d in problem.dest.of_object[j] if problem.dest.first_ok[d]
              and not problem.dest.blocks_access[d, t] and not problem.dest.hides_face[d, t]
              and not sweeps(problem, int(d), avoid)]
        removes = [d for d in ok if problem.dest.kind[d] == REMOVE]
        others = sorted((d for d in ok if problem.dest.kind[d] != REMOVE),
                        key=lambda d: -abs(float(problem.dest.lo[d][1] + problem.dest.hi[d][1])
                                           / 2.0 - target_y))
        out += removes + others[:AHEAD_DESTINATIONS]
    return out


def _two_ahead(belief: ShelfBelief, problem: SearchProblem, params: SearchParams,
               rng: np.random.Generator, blockers: int,
               avoid: np.ndarray) -> tuple[Key, int] | None:
    """The best first move of a third object by what the clearing move after it leaves in
    the target's path (see the module docstring); None when no pair clears anything."""
    best: tuple[tuple[int, int, int, int, float, int], Key] | None = None
    for d in _first_moves(problem, blockers, avoid):
        after = predicted_belief(belief, problem, d)
        slots = params.tray.tray_slots - int(problem.dest.kind[d] == REMOVE)
        nxt = clearance_problem(after, params.updated(tray_slots=max(0, slots)), rng)
        left_now = target_blockers(nxt)
        if left_now & int(WALL):
            continue
        first_kind = 0 if problem.dest.kind[d] == REMOVE else 1
        if not _bits(left_now, len(nxt.objects) - 1):
            key: Key = (0, 0, 0.0, first_kind, 0.0, d)
        else:
            second = _best_move(nxt, left_now, avoid)
            if second is None:
                continue
            key = (second[0][0], second[0][1], second[0][2], first_kind, 0.0, d)
        # Escapes within the margin count as equal: then a remove first (it walls nothing in).
        rank = (key[0], key[1], int(key[2] / AHEAD_ESCAPE_MARGIN), first_kind, key[2], d)
        if best is None or rank < best[0]:
            best = (rank, key)
    return None if best is None else (best[1], best[1][5])

