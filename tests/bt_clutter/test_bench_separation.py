"""The separation benchmark's set-up and scoring, without a simulator."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from bt_clutter.benchmarks.separation import (
    ARRANGEMENTS,
    describe_miss,
    exact_gap,
    placement,
    separated,
    smallest_separating,
)
from bt_clutter.sim.shelf_scenes import footprint_gap, make_object, validate_objects


@pytest.mark.parametrize("arrangement", ARRANGEMENTS)
@pytest.mark.parametrize("clearance", [0.005, 0.015, 0.03])
def test_placements_keep_the_exact_clearance_and_vary_by_frame(arrangement, clearance):
    pairs = [placement(arrangement, clearance, seed=0, frame=f) for f in range(6)]
    for a, b in pairs:
        assert exact_gap(a, b) == pytest.approx(clearance, abs=1e-6)
        assert footprint_gap(a, b) <= clearance + 1e-6  # the scenes' check is a lower bound
        target = make_object("salt_shaker", "red", 0.74, 0.3, target=True)
        assert validate_objects([a, b, target]) == []  # on the shelf, not overlapping
        along = (b.x - a.x) if arrangement == "front-behind" else (b.y - a.y)
        assert along > 0
    assert len({(round(a.x, 6), round(a.y, 6)) for a, _ in pairs}) == len(pairs)
    assert placement(arrangement, clearance, 0, 3) == placement(arrangement, clearance, 0, 3)


def test_exact_gap_of_a_turned_box_and_a_can():
    box = make_object("tea_box", "blue", 0.0, 0.0, math.pi / 4)
    can = make_object("can", "blue", 0.1, 0.0)
    corner = 0.03 * math.sqrt(2)
    assert exact_gap(box, can) == pytest.approx(0.1 - corner - 0.032, abs=1e-9)
    assert exact_gap(can, box) == exact_gap(box, can)


def _box(lo, hi):
    return SimpleNamespace(measured_lo=np.array(lo), measured_hi=np.array(hi))


def test_separated_needs_two_boxes_one_on_each_object():
    a = make_object("tea_box", "blue", 0.55, 0.0)
    b = make_object("can", "blue", 0.55, 0.08)
    on_a = _box([0.52, -0.03, 0.62], [0.58, 0.03, 0.76])
    on_b = _box([0.518, 0.048, 0.62], [0.58, 0.112, 0.75])
    both = _box([0.52, -0.03, 0.62], [0.58, 0.112, 0.76])
    assert separated([on_b, on_a], [a, b])
    assert not separated([both], [a, b])
    assert not separated([on_a, on_a], [a, b])


def test_a_miss_is_described_by_what_stood_and_what_perception_reported():
    a = make_object("tea_box", "blue", 0.55, 0.0)
    b = make_object("can", "blue", 0.64, 0.0)
    both = SimpleNamespace(measured_lo=np.array([0.52, -0.03, 0.62]),
                           measured_hi=np.array([0.62, 0.03, 0.76]), points=1300)
    line = describe_miss("front-behind", 1.5, 7, [both], [a, b])
    assert line.startswith("front-behind 1.5 cm frame 7: merged or lost;")
    assert "tea_box at (0.550, 0.000), can at (0.640, 0.000)" in line
    assert "(0.570, 0.000) 10.0 x 6.0 cm, 1300 px" in line
    assert ": over-split;" in describe_miss("side-by-side", 3.0, 0, [both] * 3, [a, b])


def test_smallest_separating_clearance_holds_from_there_up():
    table = {("front-behind", 0.5): 0.9, ("side-by-side", 0.5): 1.0,
             ("front-behind", 1.0): 1.0, ("side-by-side", 1.0): 0.99,
             ("front-behind", 1.5): 0.98, ("side-by-side", 1.5): 1.0,
             ("front-behind", 2.0): 1.0, ("side-by-side", 2.0): 1.0}
    assert smallest_separating(table) == 2.0
    table[("front-behind", 1.5)] = 1.0
    assert smallest_separating(table) == 1.0
    table[("front-behind", 2.0)] = 0.5
    assert smallest_separating(table) is None


@pytest.mark.sim
@pytest.mark.slow
def test_a_box_before_a_lower_can_separates_under_depth_noise():
    """Frames 2 and 10 of seed 0 merged a tea box and the can 3 cm behind it under the
    Kinect model until the split's "near the top" band took the measured noise into
    account; every frame of the first 12 separates now."""
    from bt_clutter.benchmarks.separation import measure

    table = measure(["front-behind"], [3.0], 12, 0, "tea_box", depth_noise="kinect")
    assert table[("front-behind", 3.0)] == 1.0
