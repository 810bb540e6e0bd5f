"""A piled brick needs support: a half-hidden 2x2 under it becomes a 2x4."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import table_points

from bt_clutter.perception.support import Footprint, support, support_upgrades

W, L4, H = 0.0318, 0.0636, 0.0192


def foot(x, y, size="2x2", level=0, yaw=0.0):
    length = L4 if size == "2x4" else W
    return Footprint(np.array([x, y]), yaw, length, W, H * (level + 1), size)


def test_the_hidden_half_of_a_2x4_under_a_piled_brick():
    # True scene: a 2x4 at x 0.5..0.5636, a 2x2 on its right half. Seen: the left half.
    seen_low = foot(0.5159, 0.0)
    piled = foot(0.5477, 0.0, level=1)
    assert support(piled, [seen_low]) == pytest.approx(0.0, abs=0.15)
    table = table_points([("2x4", 0.5318, 0.0, 0.0)])
    up = support_upgrades([seen_low, piled], table, 0.0)
    assert set(up) == {0}
    assert up[0].size == "2x4"
    assert up[0].center == pytest.approx([0.5318, 0.0], abs=1e-3)
    assert support(piled, [up[0]]) == 1.0


def test_no_upgrade_where_the_table_shows_or_the_pile_is_held():
    seen_low = foot(0.5159, 0.0)
    piled = foot(0.5477, 0.0, level=1)
    # The table is seen all around the 2x2: the piled brick must rest on something else.
    table = table_points([("2x2", 0.5159, 0.0, 0.0)])
    assert support_upgrades([seen_low, piled], table, 0.0) == {}
    # A pile already standing on a brick below needs nothing.
    held = foot(0.50, 0.0, level=1)
    under = foot(0.50, 0.0, size="2x4")
    assert support_upgrades([under, held], np.zeros((0, 3)), 0.0) == {}


def test_no_upgrade_that_would_still_leave_the_pile_unsupported():
    # The extension would hold only a third of the piled brick: something unseen holds
    # it up (a hidden brick under it), not this 2x2's other half.
    seen_low = foot(0.5159, 0.0)
    piled = foot(0.5636 + 0.005, 0.0, level=1)
    ext = foot(0.5318, 0.0, size="2x4")
    assert 0.0 < support(piled, [ext]) < 0.5
    table = table_points([("2x4", 0.5318, 0.0, 0.0), ("2x2", 0.5686, 0.0, 0.0)])
    assert support_upgrades([seen_low, piled], table, 0.0) == {}
