"""Region states from height, neighbours and footprints (thesis 2.3)."""

from __future__ import annotations

from bt_clutter.beliefs.table import RegionState
from bt_clutter.geometry.footprints import is_oversize
from bt_clutter.perception.states import PILE_HEIGHT, region_state


def test_states():
    one = [(0.0318, 0.0318)]
    assert region_state(0.0192, [0, 0], one * 2) == RegionState.UNCLUTTERED
    assert region_state(0.0192, [1, 1], one * 2) == RegionState.CLUTTERED
    assert region_state(0.0384, [1, 1], one * 2) == RegionState.PILED
    assert region_state(PILE_HEIGHT + 1e-4, [0, 0], one * 2) == RegionState.PILED
    # a pile is higher than PILE_HEIGHT (the rule is strict): exactly at it is not one
    assert region_state(PILE_HEIGHT, [0, 0], one * 2) == RegionState.UNCLUTTERED
    assert region_state(PILE_HEIGHT, [1, 0], one * 2) == RegionState.CLUTTERED
    # One brick of a known footprint is a pile only above a brick-on-its-side height.
    assert region_state(PILE_HEIGHT + 1e-4, [0], one) == RegionState.UNCLUTTERED
    assert region_state(0.0384, [0], one) == RegionState.PILED
    # Two same-coloured 2x4 merged end to end: one over-long "brick" is clutter.
    assert region_state(0.0192, [0], [(0.127, 0.0318)]) == RegionState.CLUTTERED


def test_oversize():
    assert not is_oversize(0.066, 0.034)
    assert is_oversize(0.08, 0.03)
    assert is_oversize(0.06, 0.05)
