"""Clearing the seen target's grasp path (plan_clearance) on hand-built shelf beliefs:
two moves ahead when no single move clears it, and a partly hidden target's "out of
reach" not taken as final. Pure geometry (no pybullet): the camera's free space is the
slab test from its eye past the boxes."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief, VoxelBelief, VoxelGrid
from bt_clutter.domain.shelf import CAMERA_EYE, SHELF
from bt_clutter.geometry.shelf import FrontReach, box_rects, rects_overlap, segments_hit_boxes
from bt_clutter.planners.shelf import REMOVE, SearchParams
from bt_clutter.planners.shelf.clearance import (
    OUT_OF_REACH,
    clearance_problem,
    plan_clearance,
    predicted_belief,
    target_blockers,
)
from bt_clutter.planners.shelf.settings import WALL

EYE = np.array(CAMERA_EYE)
Z = SHELF.support_z


def box(i: int, x0: float, y0: float, x1: float, y1: float, height: float,
        target: bool = False) -> ObjectBox:
    lo, hi = np.array([x0, y0, Z]), np.array([x1, y1, Z + height])
    return ObjectBox(i, lo, hi, lo, hi, np.array([0.85, 0.1, 0.1] if target else [0.2, 0.3, 0.8]),
                     100, is_target=target)


def belief(objects: list[ObjectBox], target: ObjectBox | None) -> ShelfBelief:
    """The boxes as perceived, the voxels the camera sees past them free."""
    lo = np.array([SHELF.front_x, SHELF.center_y - SHELF.half_width, Z])
    hi = np.array([SHELF.back_x, SHELF.center_y + SHELF.half_width, Z + 0.2])
    grid = VoxelGrid.from_bounds(lo, hi, 0.01)
    every = [*objects, *([target] if target is not None else [])]
    blo, bhi = np.array([o.lo for o in every]), np.array([o.hi for o in every])
    occupied = grid.in_boxes(blo, bhi)
    free = ~segments_hit_boxes(EYE, grid.centers(), blo, bhi).any(axis=1) & ~occupied
    return ShelfBelief(0.0, np.array([0, 0, 1.0, -Z]), Z, lo, hi, EYE, list(objects), target,
                       VoxelBelief(grid, free, occupied))


PARAMS = SearchParams.of(k_v=30, tray_slots=1)
# The target by the -Y wall behind a box too wide to grasp; a graspable box stands where
# that one would have to be pushed to clear the hand's path (its housing is 21 cm wide).
TARGET_BOX = box(-1, 0.625, -0.27, 0.665, -0.215, 0.096, target=True)
WIDE = box(0, 0.516, -0.281, 0.605, -0.192, 0.137)
THIRD = box(1, 0.519, -0.10, 0.584, -0.036, 0.166)


def test_a_third_object_is_moved_when_no_single_move_clears_the_path():
    start = belief([WIDE, THIRD], TARGET_BOX)
    first = plan_clearance(start, PARAMS, np.random.default_rng(0))
    assert not first.exhausted, first.reason
    (move,) = first.moves
    assert move.object == THIRD.id  # not the wide one: no push of it alone clears the path
    # On the belief the planner predicts after that move, a push of the wide box clears
    # the target's path entirely.
    rng = np.random.default_rng(0)
    problem = clearance_problem(start, PARAMS, rng)
    d = next(d for d in problem.dest.of_object[1] if problem.move(int(d)).dest_lo == move.dest_lo)
    after = predicted_belief(start, problem, int(d))
    slots = PARAMS.updated(tray_slots=PARAMS.tray.tray_slots - int(move.kind == REMOVE))
    second = plan_clearance(after, slots, np.random.default_rng(1))
    (push,) = second.moves
    assert push.object == WIDE.id and push.kind == "push"
    # As far as a push goes (out of the path where planned; landing PUSH_SHORTFALL short,
    # as pushes do, it would still stand in it, so the gain counts it as still there).
    assert push.displacement[1] > 0.14 and second.gain == 0.0


def test_without_the_third_object_one_push_clears():
    plan = plan_clearance(belief([WIDE], TARGET_BOX), PARAMS, np.random.default_rng(0))
    (push,) = plan.moves
    assert push.object == WIDE.id and push.kind == "push" and push.displacement[1] > 0.14


def test_the_predicted_belief_after_a_remove():
    start = belief([WIDE, THIRD], TARGET_BOX)
    problem = clearance_problem(start, PARAMS, np.random.default_rng(0))
    d = next(int(d) for d in problem.dest.of_object[1] if problem.dest.kind[d] == REMOVE)
    after = predicted_belief(start, problem, d)
    assert [o.id for o in after.objects] == [WIDE.id]
    assert after.target is start.target
    assert after.voxels is not None and start.voxels is not None
    grid = after.voxels.grid
    inside = grid.in_boxes(THIRD.lo + 0.011, THIRD.hi - 0.011)
    assert after.voxels.free[inside].all() and not start.voxels.free[inside].any()
    # What only the removed box hid is predicted seen; what the wide box hides is not.
    behind_wide = grid.in_boxes(np.array([0.69, -0.26, Z + 0.02]), np.array([0.72, -0.23, Z + 0.1]))
    assert not after.voxels.free[behind_wide].any()


def test_a_partly_hidden_target_out_of_reach_is_uncovered_first():
    # Seen only as a sliver deep by the wall (what perception makes of a side face behind
    # a box): its path meets the wall as perceived, but something hides the rest of it.
    sliver = box(-1, 0.70, -0.335, 0.74, -0.325, 0.096, target=True)
    front = box(0, 0.52, -0.26, 0.585, -0.20, 0.166)
    hidden = belief([front], sliver)
    problem = clearance_problem(hidden, PARAMS, np.random.default_rng(0))
    assert problem.hidden_by[-1] != 0 and target_blockers(problem) & int(WALL)
    plan = plan_clearance(hidden, PARAMS, np.random.default_rng(0))
    assert not plan.exhausted and [m.object for m in plan.moves] == [front.id]
    # Seen whole and still out of reach: final.
    seen = belief([box(0, 0.52, -0.10, 0.585, -0.04, 0.166)], sliver)
    assert plan_clearance(seen, PARAMS, np.random.default_rng(0)).reason == OUT_OF_REACH


def test_when_nothing_else_moves_a_place_may_wall_another_object_in():
    # Every place of the box in front of the target would stand in the path of, or hide,
    # one of the boxes of the row behind (which the search's placement rules keep clear).
    target = box(-1, 0.66, -0.025, 0.70, 0.03, 0.096, target=True)
    row = [box(k + 1, 0.58, y - 0.03, 0.64, y + 0.03, 0.15)
           for k, y in enumerate((-0.25, -0.12, 0.12, 0.25))]
    front = box(0, 0.47, -0.03, 0.53, 0.03, 0.15)
    crowded = belief([front, *row], target)
    strict = PARAMS.updated(tray_slots=0)
    assert len(clearance_problem(crowded, strict, np.random.default_rng(0)).dest.of_object[0]) == 0
    plan = plan_clearance(crowded, strict, np.random.default_rng(0))
    (move,) = plan.moves
    assert move.object == front.id and plan.gain > 0
    # ... but never into the target's path.
    path = clearance_problem(crowded, strict, np.random.default_rng(0)).access_rects[-1]
    dest = box_rects(np.asarray(move.dest_lo), np.asarray(move.dest_hi))
    assert not rects_overlap(dest, path).any()


# A reach model shaped like the Panda's (sim/shelf_reach.py; as in test_shelf_angled_hand):
# straight in 0.58 m deep (0.50 by the walls), the angled hand 0.74 m up to |y| 0.2875.
YS = np.round(np.arange(-SHELF.half_width, SHELF.half_width + 1e-9, 0.025), 4)
EDGE = np.abs(YS) > 0.24
ANGLED_YS = np.round(np.r_[-np.arange(0.35, 0.149, -0.0125), np.arange(0.15, 0.351, 0.0125)], 4)
REACH = FrontReach(
    YS, np.where(EDGE, 0.50, 0.58), np.where(EDGE, 0.50, 0.56),
    np.where(EDGE, 0.50, 0.74), np.where(EDGE, 0.50, 0.68),
    tray_depths=np.array([0.05, 0.07, 0.09]),
    tray_reached=np.array([[[False] * 3, [True] * 3], [[True] * 3, [True] * 3]]),
    angled_ys=ANGLED_YS,
    angled_grasp_x=np.where(np.abs(ANGLED_YS) <= 0.2875, 0.74, 0.69))


def test_a_target_seen_narrower_than_it_is_is_uncovered_first():
    # Seen 7 mm across deep by the -Y wall, past the edge of a box in front (which hides
    # no point of what was seen; n6-d2-s0 of the fetch experiment, with noise): out of
    # reach as perceived, but the target is 4 cm across, so that is not final: the box
    # standing in its path is moved first.
    sliver = box(-1, 0.733, -0.257, 0.773, -0.250, 0.096, target=True)
    front = box(0, 0.434, -0.247, 0.499, -0.189, 0.125)
    start = belief([front], sliver)
    params = PARAMS.updated(reach=REACH)
    problem = clearance_problem(start, params, np.random.default_rng(0))
    assert problem.hidden_by[-1] == 0 and target_blockers(problem) & int(WALL)
    plan = plan_clearance(start, params, np.random.default_rng(0))
    assert not plan.exhausted and [m.object for m in plan.moves] == [front.id]
    # Seen 4 cm across there: out of reach, final.
    whole = box(-1, 0.733, -0.273, 0.773, -0.233, 0.096, target=True)
    assert plan_clearance(belief([front], whole), params,
                          np.random.default_rng(0)).reason == OUT_OF_REACH


def test_a_place_is_taken_across_from_the_target_and_never_by_a_full_tray():
    # The target by the +Y side behind a box: of the places clearing its path, the one
    # farthest across (out of the way of what is cleared next) is by the -Y wall ...
    target = box(-1, 0.62, 0.08, 0.66, 0.12, 0.096, target=True)
    front = box(0, 0.47, 0.07, 0.53, 0.13, 0.15)
    start = belief([front], target)
    strict = PARAMS.updated(tray_slots=0)
    (move,) = plan_clearance(start, strict, np.random.default_rng(0)).moves
    problem = clearance_problem(start, strict, np.random.default_rng(0))  # the plan's own
    clearing = [d for d in problem.dest.of_object[0] if problem.dest.first_ok[d]
                and not problem.dest.blocks_access[d, -1] and not problem.dest.hides_face[d, -1]]
    ys = [(problem.dest.lo[d][1] + problem.dest.hi[d][1]) / 2.0 for d in clearing]
    assert max(ys) - min(ys) > 0.2  # places on both sides of the target's path
    y = (move.dest_lo[1] + move.dest_hi[1]) / 2.0
    assert y < -0.15 and y <= min(ys) + 0.01
    # ... but while the tray holds something, no hand places by it: the hand's housing
    # (21 cm wide) would sweep what stands on the tray, in front of the -Y side.
    avoid = np.array([[0.21, -0.49, 0.45, -0.31]])
    (move,) = plan_clearance(start, strict, np.random.default_rng(0), avoid=avoid).moves
    assert move.object == front.id
    y = (move.dest_lo[1] + move.dest_hi[1]) / 2.0
    assert y - problem.hands[0].palm_half_width > avoid[0, 3]


def test_a_clearing_move_the_robot_refused_is_not_planned_again(write_tree):
    # The plan_target_clearance node: after the robot refused its move (failed_targets,
    # as a primitive node records it), the next step plans another one.
    import py_trees
    from py_trees.common import Status

    from bt_clutter.beliefs.shelf import Move
    from bt_clutter.loader import load_tree

    loaded = load_tree(write_tree("""
        tree: t
        inputs: [belief]
        root: {plan_target_clearance: {k_v: 30}}
    """))
    loaded.seed_blackboard()
    bb = py_trees.blackboard.Blackboard
    bb.set("/belief", belief([WIDE, THIRD], TARGET_BOX))

    def plan() -> Move:
        loaded.root.tick_once()
        assert loaded.root.status == Status.SUCCESS, loaded.root.feedback_message
        return Move.from_dict(bb.get("/plan")[0])

    first = plan()
    bb.set("/failed_targets", [{"reason": "collision", "target": first.as_dict()}])
    second = plan()
    # Not the same move again, nor one landing where it would (the planner's refusal
    # matching); without the memory the plan takes about the same place again.
    centre = [(np.asarray(m.dest_lo[:2]) + np.asarray(m.dest_hi[:2])) / 2.0
              for m in (first, second)]
    radius = SearchParams().refusals.refused_radius
    assert second.object != first.object or second.kind != first.kind or (
        np.linalg.norm(centre[1] - centre[0]) > radius)
    py_trees.blackboard.Blackboard.clear()


def test_escape_counts_the_way_out_of_the_path_to_its_open_side():
    from bt_clutter.planners.shelf.clearance import NO_ESCAPE, escape

    # A 21 cm band of path (y 0.13-0.34) against a wall at 0.36: a 9 cm pot inside it can
    # only leave towards -Y, however far it is pushed towards the wall.
    path = np.array([[0.3, 0.13, 0.65, 0.34]])
    inside = (-0.36, 0.36)
    now = escape(path, np.array([0.51, 0.165, Z]), np.array([0.555, 0.255, Z]), inside)
    assert now == pytest.approx(0.255 - 0.13)
    towards_open = escape(path, np.array([0.51, 0.105, Z]), np.array([0.555, 0.195, Z]), inside)
    towards_wall = escape(path, np.array([0.51, 0.245, Z]), np.array([0.555, 0.335, Z]), inside)
    assert towards_open < now < towards_wall  # the same area in the path all three
    assert escape(path, np.array([0.51, 0.03, Z]), np.array([0.555, 0.12, Z]), inside) == 0.0
    # No room on either side: never 0, and more than any real way out.
    assert escape(path, np.array([0.51, 0.165, Z]), np.array([0.555, 0.255, Z]),
                  (0.05, 0.36)) > NO_ESCAPE
