"""Clear the seen target's grasp path: the search planner's moves with another objective.

Once perception sees the target, fetching it needs the front hand's path to it
(fingers, housing and wrist footprints, as the planner checks every grasp) free
of other boxes. :func:`plan_clearance` builds the search's
:class:`~bt_clutter.planners.shelf.SearchProblem` on the belief with the target
as one more box (so no destination is sampled on it, into its grasp path, or
hiding it: the planner's own placement rules), then scores each valid move of
an object in the way by the objective **"the target's grasp path is clear"**:
the fewest objects left in the path after the move, then the least of the moved
object's footprint left in it (a wide object pushed part of the way out is
progress: the next step pushes it further), removes to the tray first on ties;
a push against a side wall (which the hand could not push back, and which
walls the object in where no further push fits) only when it leaves fewer
objects in the path than every other move. An object in the way that cannot be moved
now (itself hidden or blocked) makes what hides or blocks it the next thing to
clear, one level at a time. The target itself is never moved by this plan.

    plan = plan_clearance(belief, SearchParams.of(k_t=200), rng)
    plan.moves        # () once the path is clear (plan.gain == 1.0)

``gain`` is the fraction of the objects in the target's path now that the plan
takes out of it; ``exhausted`` with a reason when nothing can clear it
(``target not seen``, ``target out of reach``, ``no valid moves``).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from bt_clutter.beliefs.shelf import Move, ShelfBelief
from bt_clutter.planners.shelf.problem import SearchProblem
from bt_clutter.planners.shelf.settings import NO_MOVES, REMOVE, WALL, SearchParams, ShelfPlan

NOT_SEEN = "target not seen"
OUT_OF_REACH = "target out of reach"
# Target-pose samples the problem draws: unused by this objective, kept few for speed.
CLEARANCE_SAMPLES = 200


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


def _best_move(problem: SearchProblem, blockers: int) -> tuple[tuple[int, float, int, int], int] | None:
    """The move of ``blockers`` (or of what hides or blocks them) that leaves the fewest
    objects in the target's path, then the least of the moved one's footprint in it (an
    object pushed part of the way out is progress), a remove first; None when none helps."""
    n = len(problem.objects)
    t = n - 1
    path = problem.access_rects[t]
    movable = problem.movable_now()
    movable[t] = False
    # What to clear: the objects in the path, or (none of them movable now) what hides or
    # blocks them, one level further each time.
    wanted, seen = blockers, 0
    while wanted and not any(movable[i] for i in _bits(wanted, t)):
        seen |= wanted
        nxt = 0
        for i in _bits(wanted, t):
            nxt |= int(problem.hidden_by[i]) | int(problem.access_blockers[i])
        wanted = nxt & ~int(WALL) & ~seen & ~(1 << t)
    best: tuple[tuple[int, float, int, int], int] | None = None
    for i in _bits(wanted, t):
        if not movable[i]:
            continue
        in_path_now = bool(blockers >> i & 1)
        now = _overlap(path, problem.lo[i], problem.hi[i])
        for d in problem.dest.of_object[i]:
            d = int(d)
            if not problem.dest.first_ok[d] or problem.dest.hides_face[d, t]:
                continue
            still = bool(problem.dest.blocks_access[d, t])
            area = _overlap(path, problem.dest.lo[d], problem.dest.hi[d]) if still else 0.0
            if still and (not in_path_now or area >= now - 1e-6):
                continue  # puts it into the path, or no nearer out of it
            left = len(_bits(blockers & ~(1 << i), t)) + int(still)
            key = (left, area, 0 if problem.dest.kind[d] == REMOVE else 1, d)
            if best is None or key < best[0]:
                best = (key, d)
    return best


def plan_clearance(belief: ShelfBelief, params: SearchParams,
                   rng: np.random.Generator) -> ShelfPlan:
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
        return done((), 0.0, OUT_OF_REACH)
    in_path = _bits(blockers, t)
    if not in_path:
        return done((), 1.0)
    best = _best_move(problem, blockers)
    chosen = problem
    if params.push.keep_pushes_reversible and (best is None or best[0][0] > 0):
        bold = clearance_problem(belief, params.updated(keep_pushes_reversible=False), rng)
        alt = _best_move(bold, blockers)
        if alt is not None and (best is None or alt[0][0] < best[0][0]):
            best, chosen = alt, bold
    if best is None:
        names = ", ".join(f"object {problem.objects[i].id}" for i in in_path)
        return done((), 0.0, f"{NO_MOVES}: nothing moves {names} out of the target's path")
    cleared = len(in_path) - best[0][0]
    return done((chosen.move(best[1]),), cleared / len(in_path))
