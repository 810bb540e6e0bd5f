"""Choosing perturbations on a belief: candidates, the push model's ranking, exact plans."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.table import Brick, Region, RegionState, TableBelief
from bt_clutter.domain.duplo import BRICK_WIDTH
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.geometry.grasp import Grasp, pickable_bricks
from bt_clutter.primitives.choices import SpreadChoice, TumbleChoice
from bt_clutter.primitives.pick_drop import PickDrop, PickDropParams
from bt_clutter.primitives.spread import Spread, SpreadParams
from bt_clutter.primitives.tumble import Tumble, TumbleParams
from bt_clutter.tasks.perturbation import (
    rank_candidates,
    regions_without_pickable,
    spread_choices,
)

W = BRICK_WIDTH


def brick(i, x, y, color, size="2x4", level=0, neighbours=1):
    length = 0.0636 if size == "2x4" else W
    us = (np.arange(round(length / 0.003)) + 0.5) * 0.003 - length / 2
    vs = (np.arange(round(W / 0.003)) + 0.5) * 0.003 - W / 2
    gu, gv = np.meshgrid(us, vs)
    top = 0.0192 * (level + 1)
    pts = np.c_[x + gu.ravel(), y + gv.ravel(), np.full(gu.size, top)]
    return Brick(id=i, region=0, points=pts, colors=np.zeros_like(pts),
                 centroid=np.array([x, y, top - 0.0096]), yaw=0.0,
                 extent=np.array([length, W, top]), top_z=top, color=color, size=size,
                 neighbours=neighbours)


def belief_of(bricks, state=RegionState.CLUTTERED):
    cloud = np.concatenate([b.points for b in bricks])
    region = Region(0, state, [b.id for b in bricks], cloud.min(0), cloud.max(0), cloud)
    return TableBelief(0.0, 0.0, list(bricks), [region], cloud)


def test_the_best_spread_separates_two_bricks_side_by_side():
    belief = belief_of([brick(0, 0.50, 0.0, "red"), brick(1, 0.50, W + 0.001, "blue")])
    assert pickable_bricks(belief, PANDA_HAND) == {}
    regions = regions_without_pickable(belief, [])
    assert [r.id for r in regions] == [0]
    ranked = rank_candidates(belief, regions, Spread(), Tumble(), PANDA_HAND, [])
    assert len(ranked) == len(spread_choices(belief, regions[0]))  # not piled: no tumbles
    best = ranked[0]
    assert best.kind == "spread" and best.outcome.pickable == {0, 1}
    assert all(c.rank >= best.rank for c in ranked)
    # The thesis' own choice (most neighbours, smaller extents) is among the candidates.
    assert sum(c.thesis for c in ranked) == 1


def test_regions_with_a_pickable_brick_are_left_alone():
    belief = belief_of([brick(0, 0.50, 0.0, "red"), brick(1, 0.50 + 0.0646, 0.0, "blue")])
    can = pickable_bricks(belief, PANDA_HAND)
    assert set(can) == {0, 1}  # end to end: both pickable although cluttered
    assert regions_without_pickable(belief, can) == []


def test_chosen_perturbations_plan_exactly_what_was_chosen():
    belief = belief_of([brick(0, 0.50, 0.0, "red"), brick(1, 0.50, W + 0.001, "blue"),
                        brick(2, 0.50, 0.0, "green", size="2x2", level=1)],
                       state=RegionState.PILED)
    region = belief.regions[0]
    plan = Spread().plan(belief, SpreadChoice(region, 1, (("y", 1),)), SpreadParams())
    assert [(p.brick, p.axis, p.sign) for p in plan.pushes] == [(1, "y", 1)]
    assert plan.pushes[0].end[1] > plan.pushes[0].start[1]
    sweep = Tumble().plan(belief, TumbleChoice(region, "y", -1), TumbleParams())
    assert sweep.axis == "y" and sweep.sign == -1
    wps = sweep.waypoints
    assert wps[-1][1] < wps[0][1]
    # A tumble's fallback spreads the same region by the thesis' rule.
    assert Spread().plan(belief, TumbleChoice(region, "x", 1), SpreadParams()).region == region.id


def test_pick_drop_takes_the_grasp_perception_found():
    belief = belief_of([brick(0, 0.50, 0.0, "red", size="2x2", neighbours=0)])
    g = Grasp(0, np.array([0.501, 0.002]), 1.2, 0.004, 0.042)
    plan = PickDrop().plan(belief, g, PickDropParams())
    assert plan.yaw == pytest.approx(1.2)
    assert plan.opening == pytest.approx(0.042)
    assert plan.grasp[:2] == pytest.approx([0.501, 0.002])
    assert plan.grasp[2] == pytest.approx(0.004 + PANDA_HAND.fingertip_below_target)
    # A plain brick target still opens fully (the thesis' pick).
    assert PickDrop().plan(belief, belief.bricks[0], PickDropParams()).opening is None
