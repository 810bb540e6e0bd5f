"""The reach table's questions that the contextual shelf search asks (pure)."""

from __future__ import annotations

import numpy as np

from bt_clutter.domain.shelf import FRONT_HAND, PITCHED_HAND
from bt_clutter.geometry.shelf import FrontReach


def test_rows_grasped_counts_the_rows_whose_front_grasp_is_within_the_deepest_grasp() -> None:
    ys = np.array([-0.2, 0.0, 0.2])
    level = np.array([np.nan, 0.57, 0.55])  # the deepest level grasp is 0.57 m, mid-shelf
    reach = FrontReach(ys, level, level, np.full(3, 0.75), np.full(3, 0.75))
    fronts = [0.51, 0.60, 0.69]  # the standard shelf's three rows
    assert reach.rows_grasped(fronts, FRONT_HAND) == 1  # 0.53 reached, 0.62 not
    assert reach.rows_grasped(fronts, PITCHED_HAND, "front_pitched") == 3
    # a row beyond an unreached one is not counted, nor is any row without a table
    assert reach.rows_grasped([0.51, 0.70, 0.52], FRONT_HAND) == 1
    empty = FrontReach(ys, np.full(3, np.nan), np.full(3, np.nan), level, level)
    assert empty.rows_grasped(fronts, FRONT_HAND) == 0
