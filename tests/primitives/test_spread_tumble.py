"""panda.spread and panda.tumble: planning on hand-made beliefs, and their effect in pybullet."""

from __future__ import annotations

import numpy as np
import pytest
from truth_belief import run, truth_belief

from bt_clutter import registry
from bt_clutter.beliefs.table import RegionState
from bt_clutter.domain.duplo import BRICK_SIZES, BrickSpec
from bt_clutter.domain.tabletop import TABLE_TOP_Z
from bt_clutter.primitive import FailureReason, PrimitiveFailure, plan_primitive
from bt_clutter.primitives.spread import Spread, SpreadParams
from bt_clutter.primitives.tumble import Tumble, TumbleParams
from bt_clutter.sim.tabletop import TabletopWorld

pytestmark = pytest.mark.sim

H = BRICK_SIZES["2x2"][2]
G = BRICK_SIZES["2x2"][0] + 0.001  # centre distance of touching 2x2 bricks


# A cluttered region: B, a 2x4 at (0.50, -0.03), touches four 2x2 bricks (one on each
# side); two more extend the region far to +X and +Y of B, so B goes to -X and -Y.
XA = BRICK_SIZES["2x4"][0] / 2 + BRICK_SIZES["2x2"][0] / 2 + 0.001
YA = BRICK_SIZES["2x4"][1] / 2 + BRICK_SIZES["2x2"][1] / 2 + 0.001
CLUTTER = [
    BrickSpec("2x4", "red", 0.50, -0.03, H / 2),  # B: 4 neighbours
    BrickSpec("2x2", "blue", 0.50 + XA, -0.03, H / 2),
    BrickSpec("2x2", "green", 0.50 - XA, -0.03, H / 2),
    BrickSpec("2x2", "yellow", 0.50, -0.03 + YA, H / 2),
    BrickSpec("2x2", "blue", 0.50, -0.03 - YA, H / 2),
    BrickSpec("2x2", "green", 0.50 + XA + G, -0.03, H / 2),
    BrickSpec("2x2", "red", 0.50, -0.03 + YA + G, H / 2),
]


def test_registered():
    assert registry.default_registry().get("primitive", "panda.spread").target is Spread
    assert registry.default_registry().get("primitive", "tabletop.tumble").target is Tumble
    assert registry.default_registry().get("primitive", "tabletop.tumble").params["axis"].choices == ("x", "y")


def test_spread_plan_pushes_b_towards_the_closer_boundaries():
    belief = truth_belief(CLUTTER)
    region = belief.regions[0]
    assert region.state == RegionState.CLUTTERED
    plan = Spread().plan(belief, region, SpreadParams(max_bricks=10))
    first, second = plan.pushes
    assert first.brick == 0 and first.axis == "x" and first.sign == -1
    assert second.axis == "y" and second.sign == -1
    # the Y push starts where the X push left B
    assert second.start[0] == pytest.approx(first.end[0])
    # fingers on B's top, pressing a little
    assert first.start[2] < TABLE_TOP_Z + H + 0.0072


def test_spread_without_target_takes_the_most_cluttered_region():
    specs = CLUTTER + [BrickSpec("2x2", "red", 0.40, 0.15, H / 2)]
    belief = truth_belief(specs)
    plan = Spread().plan(belief, None, SpreadParams())
    assert plan.region == belief.bricks[0].region


def test_large_regions_are_spread_by_quadrant():
    specs = [BrickSpec("2x2", "red", 0.45 + i * G, -0.05 + j * G, H / 2) for i in range(3) for j in range(3)]
    plan = Spread().plan(truth_belief(specs), None, SpreadParams(max_bricks=6))
    pushes = plan.pushes
    assert len(pushes) == 8  # 4 quadrants x (X, Y)
    assert len({p.brick for p in pushes}) == 4
    small = Spread().plan(truth_belief(specs), None, SpreadParams(max_bricks=20))
    assert len(small.pushes) == 2


def test_spread_separates_b_from_its_neighbours():
    w = TabletopWorld(CLUTTER)
    try:
        before = w.truth_bricks()
        sp = Spread()
        outcome = run(sp, w.robot, sp.plan(truth_belief(before), None, SpreadParams(max_bricks=10)))
        assert [p["axis"] for p in outcome["pushes"]] == ["x", "y"]
        w.step(0.3)
        after = w.truth_bricks()

        def separation(bricks):  # mean distance from B to the others
            return np.mean([np.hypot(b.x - bricks[0].x, b.y - bricks[0].y) for b in bricks[1:]])

        assert separation(after) > separation(before) + 0.03
        assert after[0].x < before[0].x - 0.03 and after[0].y < before[0].y - 0.03
        assert w.metrics()["lost_objects"] == 0
        assert w.metrics()["pickup_attempts"] == 0
        assert w.robot.at_home()
    finally:
        w.close()


PILE = [
    BrickSpec("2x4", "red", 0.50, 0.00, H / 2, 0.4),
    BrickSpec("2x2", "blue", 0.505, 0.003, 1.5 * H, 0.2),
]


def test_tumble_plan_sweeps_through_the_top_brick():
    belief = truth_belief(PILE)
    region = belief.regions[0]
    assert region.state == RegionState.PILED
    plan = Tumble().plan(belief, region, TumbleParams(axis="x"))
    assert plan.brick == 1
    before, p, beyond = plan.waypoints
    sign = plan.sign
    assert np.allclose(p[:2], [0.505, 0.003], atol=0.002)
    assert (p[0] - before[0]) * sign > 0 and (beyond[0] - p[0]) * sign > 0
    assert before[1] == p[1] == beyond[1]
    # above the lower brick's top, below the top brick's top
    tip = p[2] - 0.0072
    assert TABLE_TOP_Z + H < tip < TABLE_TOP_Z + 2 * H
    along_y = Tumble().plan(belief, region, TumbleParams(axis="y")).waypoints
    assert along_y[0][0] == along_y[2][0]


def test_tumble_topples_a_two_brick_pile():
    w = TabletopWorld(PILE)
    try:
        tu = Tumble()
        outcome = run(tu, w.robot, tu.plan(truth_belief(w.truth_bricks()), None, TumbleParams(axis="x")))
        assert outcome["brick"] == 1
        w.step(0.5)
        after = w.truth_bricks()
        assert all(b.z < 1.1 * H for b in after)  # both lie on the table now
        assert w.metrics()["lost_objects"] == 0
    finally:
        w.close()


def test_tumble_out_of_reach_fails_unreachable_before_moving():
    far_pile = [BrickSpec("2x2", "red", 0.80, 0.30, H / 2), BrickSpec("2x2", "blue", 0.80, 0.30, 1.5 * H)]
    w = TabletopWorld(PILE)
    try:
        q0 = w.robot.joint_positions()
        tu = Tumble()
        with pytest.raises(PrimitiveFailure) as err:
            run(tu, w.robot, tu.plan(truth_belief(far_pile), None, TumbleParams(axis="x")))
        assert err.value.reason == FailureReason.UNREACHABLE
        assert np.allclose(w.robot.joint_positions(), q0)
    finally:
        w.close()


def test_no_region_is_no_target():
    from bt_clutter.beliefs.table import TableBelief

    empty = TableBelief(stamp=0.0, table_z=0.0)
    for prim in (Spread(), Tumble()):
        with pytest.raises(PrimitiveFailure) as err:
            plan_primitive(prim, empty, None)
        assert err.value.reason == FailureReason.NO_TARGET


def test_tumble_refuses_a_region_no_higher_than_a_brick_on_its_side():
    belief = truth_belief(PILE)
    with pytest.raises(PrimitiveFailure) as err:
        Tumble().plan(belief, belief.regions[0], TumbleParams(axis="x", min_pile_height=0.05))
    assert err.value.reason == FailureReason.NO_TARGET


def test_tumble_turns_away_from_another_region():
    # the pile's top brick lies at its +x end, so the thesis' rule sweeps +x -- into
    # the region just beyond it; the sweep turns around instead
    pile = [BrickSpec("2x4", "red", 0.50, 0.00, H / 2), BrickSpec("2x2", "blue", 0.52, 0.0, 1.5 * H)]
    alone = truth_belief(pile)
    assert Tumble().plan(alone, alone.regions[0], TumbleParams(axis="x")).sign == 1
    crowded = truth_belief([*pile, BrickSpec("2x2", "green", 0.60, 0.0, H / 2)])
    region = next(r for r in crowded.regions if len(r.brick_ids) == 2)
    assert Tumble().plan(crowded, region, TumbleParams(axis="x")).sign == -1
    assert Tumble().plan(crowded, region, TumbleParams(axis="x", avoid_regions=False)).sign == 1
