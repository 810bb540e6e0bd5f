"""The arm behind the hand in the shelf's footprints: an object in the front row beside a
deep grasp, clear of the hand's housing, stands in that grasp's way through the arm's band
(the planner's grasp paths and the remove primitive alike), and a remove of the target
takes the hand whose way is clear."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from shelf_beliefs import box, synthetic_belief

from bt_clutter.beliefs.shelf import TARGET_ID
from bt_clutter.domain.shelf import PITCHED_HAND, SHELF
from bt_clutter.planners.shelf import SearchParams, SearchProblem
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives._pick_place import PickPlaceParams
from bt_clutter.primitives.remove import Remove

Z = SHELF.support_z


def deep_target_beside(neighbour_lo_y: float):
    """The target deep in the second row at y -0.09, a 14 cm box in the front row whose
    -Y side stands at ``neighbour_lo_y`` (the housing's band ends at y +0.016)."""
    neighbour = box(0, [0.47, neighbour_lo_y, Z], [0.53, neighbour_lo_y + 0.06, Z + 0.14])
    target = dataclasses.replace(box(TARGET_ID, [0.71, -0.11, Z], [0.75, -0.07, Z + 0.10]),
                                 is_target=True)
    belief = synthetic_belief([neighbour, target], lambda c: c[:, 0] < 0.70)
    return dataclasses.replace(belief, objects=[neighbour], target=target)


def test_an_object_beside_a_deep_grasp_is_in_its_way_through_the_arm():
    params = SearchParams.of(k_t=200, k_v=5)
    for lo_y, in_way in ((0.04, True), (0.10, False)):
        belief = deep_target_beside(lo_y)
        with_target = dataclasses.replace(belief, objects=[*belief.objects, belief.target])
        problem = SearchProblem.build(with_target, params, seed=0)
        assert bool(problem.access_blockers[1] & 1) == in_way, lo_y


def test_the_target_remove_takes_the_hand_whose_way_is_clear():
    # Between the two hands' arm bands: the level hand's elbow (to y +0.075) would meet
    # it, the pitched one's (to +0.065) not; the level hand does not reach there anyway.
    plan = Remove().plan(deep_target_beside(0.070), {"object": "target"}, PickPlaceParams())
    assert plan.approach == PITCHED_HAND.approach
    # Within both: refused before the arm moves, naming what is in the way.
    with pytest.raises(PrimitiveFailure) as refused:
        Remove().plan(deep_target_beside(0.03), {"object": "target"}, PickPlaceParams())
    assert refused.value.reason == FailureReason.COLLISION
    assert "the arm behind the hand reaching for the target would hit object 0" in str(
        refused.value)  # clear of the housing: only the arm meets it


def test_the_arm_band_is_empty_for_grasps_in_the_front_row():
    from bt_clutter.geometry.shelf import arm_rects

    assert len(arm_rects(PITCHED_HAND, SHELF.front_x, 0.54, 0.0)) == 0
    assert len(arm_rects(PITCHED_HAND, SHELF.front_x, 0.70, 0.0)) == 1
    assert np.all(arm_rects(PITCHED_HAND, SHELF.front_x, 0.70, 0.30)[:, 3]
                  <= SHELF.center_y + SHELF.half_width)  # never into a wall
