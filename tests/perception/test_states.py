"""Region-state rule edge cases (pure)."""

from __future__ import annotations

import numpy as np

from bt_clutter.beliefs.table import RegionState
from bt_clutter.perception.regions import drop_small
from bt_clutter.perception.states import region_state


def test_single_brick_on_its_side_is_not_a_pile():
    # a 2x2 knocked onto its side: 31.8 mm tall, footprint 31.8 x 19.2 mm
    assert region_state(0.0318, [0], [(0.0318, 0.0192)]) == RegionState.UNCLUTTERED


def test_two_stacked_bricks_are_a_pile_even_when_merged():
    assert region_state(0.0384, [0], [(0.0318, 0.0318)]) == RegionState.PILED
    assert region_state(0.0318, [1, 1], [(0.0318, 0.0318)] * 2) == RegionState.PILED


def test_drop_small_with_nothing_labelled():
    labels = np.array([-1, -1, -1])
    assert drop_small(labels, 5).tolist() == [-1, -1, -1]
