"""Pickability predicted after a push: the push model on a belief, scored by the grasp test."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.table import Brick, Region, RegionState, TableBelief
from bt_clutter.domain.duplo import BRICK_WIDTH
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.domain.tabletop import WORK_AREA_MAX, WORK_AREA_MIN
from bt_clutter.geometry.push_model import Push, evaluate, simulate
from bt_clutter.planners.push_prediction import belief_after, bodies_of, pickable_after

W = BRICK_WIDTH


def top_face(x, y, length, width, z=0.0192, step=0.003):
    us = (np.arange(round(length / step)) + 0.5) * step - length / 2
    vs = (np.arange(round(width / step)) + 0.5) * step - width / 2
    gu, gv = np.meshgrid(us, vs)
    return np.c_[x + gu.ravel(), y + gv.ravel(), np.full(gu.size, z)]


def brick(i, x, y, color="red"):
    pts = top_face(x, y, 0.0636, W)
    return Brick(id=i, region=0, points=pts, colors=np.zeros_like(pts),
                 centroid=np.array([x, y, 0.0096]), yaw=0.0,
                 extent=np.array([0.0636, W, 0.0192]), top_z=0.0192, color=color, size="2x4")


def belief_of(bricks):
    cloud = np.concatenate([b.points for b in bricks])
    region = Region(0, RegionState.CLUTTERED, [b.id for b in bricks], cloud.min(0),
                    cloud.max(0), cloud)
    return TableBelief(0.0, 0.0, list(bricks), [region], cloud)


def test_spreading_one_of_two_side_by_side_bricks_makes_both_pickable():
    belief = belief_of([brick(0, 0.50, 0.0), brick(1, 0.50, W + 0.001, "blue")])
    pickable = pickable_after(belief, PANDA_HAND)
    bodies = bodies_of(belief)
    assert pickable(bodies) == set()
    away = simulate(bodies, [Push(np.array([0.50, W + 0.001]), np.array([0.50, W + 0.051]),
                                  z=0.017, carry=1)])
    out = evaluate(bodies, away, pickable, lo=WORK_AREA_MIN, hi=WORK_AREA_MAX)
    assert out.pickable == {0, 1} and out.score == pytest.approx(2.0)
    # Pushed 20 mm along its length it still lies beside the other, under both grasps.
    along = simulate(bodies, [Push(np.array([0.50, W + 0.001]), np.array([0.52, W + 0.001]),
                                   z=0.017, carry=1)])
    out = evaluate(bodies, along, pickable, lo=WORK_AREA_MIN, hi=WORK_AREA_MAX)
    assert out.pickable == set() and out.moved == {1}


def test_belief_after_moves_points_and_keeps_fragments():
    b = brick(0, 0.50, 0.0)
    fragment = np.array([[0.45, 0.05, 0.01]])
    belief = belief_of([b])
    belief = TableBelief(0.0, 0.0, belief.bricks, belief.regions,
                         np.concatenate([belief.cloud, fragment]))
    bodies = bodies_of(belief)
    moved = simulate(bodies, [Push(np.array([0.50, 0.0]), np.array([0.52, 0.0]), z=0.017,
                                   carry=0)])
    after = belief_after(belief, moved)
    assert after.bricks[0].centroid[0] == pytest.approx(0.52)
    assert after.bricks[0].points[:, 0].mean() == pytest.approx(b.points[:, 0].mean() + 0.02)
    assert len(after.cloud) == len(belief.cloud)
    assert any(np.allclose(p, fragment[0]) for p in after.cloud)
