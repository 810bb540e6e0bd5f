"""The quasi-static push model: what a spread or tumble drives where."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bt_clutter.geometry.push_model import (
    Body,
    Push,
    evaluate,
    in_work_area,
    rect_gaps,
    simulate,
    support_fraction,
)

H = 0.0192
HALF_2x2 = np.array([0.0159, 0.0159])
HALF_2x4 = np.array([0.0318, 0.0159])


def body(i, x, y, yaw=0.0, half=HALF_2x2, level=0, points=True):
    pts = np.array([[x, y, (level + 1) * H]]) if points else np.zeros((0, 3))
    return Body(i, np.array([x, y]), yaw, half, level * H, (level + 1) * H, pts)


def test_rect_gaps():
    a = (np.array([0.0, 0.0]), 0.0, HALF_2x2)
    assert rect_gaps(*a, np.array([0.0418, 0.0]), 0.0, HALF_2x2) == pytest.approx(0.01)
    assert rect_gaps(*a, np.array([0.0218, 0.0]), 0.0, HALF_2x2) == pytest.approx(-0.01)
    # A square turned by 45 degrees reaches sqrt(2) * 15.9 mm along x.
    assert rect_gaps(*a, np.array([0.05, 0.0]), math.pi / 4, HALF_2x2) == pytest.approx(
        0.05 - 0.0159 - 0.0159 * math.sqrt(2), abs=1e-6)


def test_the_simulation_gaps_equal_rect_gaps_bit_for_bit():
    """The simulation precomputes each pair's axes (bodies never turn there); its gaps
    must be exactly rect_gaps', or the push model's choices would drift."""
    from bt_clutter.geometry.push_model import _Scene

    rng = np.random.default_rng(3)
    bodies = [body(i, *rng.uniform(0.4, 0.6, 2), yaw=float(rng.uniform(0, math.pi)),
                   half=HALF_2x4 if i % 2 else HALF_2x2) for i in range(12)]
    scene = _Scene(bodies, 0.0)
    others = np.arange(1, 12)
    for shift in (np.zeros(2), np.array([0.004, -0.002])):
        expected = rect_gaps(scene.xy[0] + shift, scene.yaw[0], scene.half[0],
                             scene.xy[others], scene.yaw[others], scene.half[others])
        got = scene.gaps(np.array([0]), (scene.xy[0] + shift)[None], others)[0]
        assert np.array_equal(got, expected)


def test_a_dragged_brick_drives_the_chain_ahead_and_leaves_the_rest():
    a, b, c = body(0, 0.50, 0.0), body(1, 0.5325, 0.0), body(2, 0.565, 0.0)
    side = body(3, 0.50, 0.0330)  # beside a, out of the path
    after = simulate([a, b, c, side], [Push(np.array([0.50, 0.0]), np.array([0.55, 0.0]),
                                            z=H - 0.002, carry=0)])
    xs = [float(x.xy[0]) for x in after]
    assert xs[0] == pytest.approx(0.55)
    assert xs[1] == pytest.approx(0.5325 + 0.05 - 0.0007, abs=0.0025)
    assert xs[2] > 0.60
    assert xs[3] == pytest.approx(0.50) and after[3].xy[1] == pytest.approx(0.033)
    # Points move with their body; the inputs are untouched.
    assert after[0].points[0, 0] == pytest.approx(0.55)
    assert a.xy[0] == pytest.approx(0.50) and a.points[0, 0] == pytest.approx(0.50)


def test_a_sweep_above_the_first_layer_topples_only_what_is_piled():
    base = body(0, 0.50, 0.0, half=HALF_2x4)
    top = body(1, 0.50, 0.0, level=1)
    neighbour = body(2, 0.50, 0.04, half=HALF_2x4)  # on the table beside the path
    sweep = Push(np.array([0.45, 0.0]), np.array([0.58, 0.0]), z=H + 0.004)
    after = simulate([base, top, neighbour], [sweep])
    assert after[0].xy == pytest.approx(base.xy) and after[2].xy == pytest.approx(neighbour.xy)
    fallen = after[1]
    assert fallen.bottom == pytest.approx(0.0)  # slid off the pile onto the table
    assert fallen.points[0, 2] == pytest.approx(H)
    assert fallen.xy[0] > 0.50 + 0.0318  # beyond the base's far end


def test_bricks_on_a_dragged_brick_ride_along():
    base = body(0, 0.50, 0.0, half=HALF_2x4)
    rider = body(1, 0.51, 0.0, level=1)
    after = simulate([base, rider], [Push(np.array([0.50, 0.0]), np.array([0.50, 0.04]),
                                          z=2 * H + 0.01, carry=0)])
    assert after[1].xy == pytest.approx([0.51, 0.04])
    assert after[1].bottom == pytest.approx(H)


def test_support_fraction():
    base = body(0, 0.50, 0.0)
    half_over = body(1, 0.5159, 0.0, level=1)
    assert support_fraction(half_over, [base, half_over]) == pytest.approx(0.6)  # 3 of 5 sample columns
    assert support_fraction(base, [base]) == 1.0


def test_work_area_and_outcome():
    lo, hi = (0.32, -0.23), (0.68, 0.23)
    assert in_work_area(body(0, 0.50, 0.0), lo, hi)
    assert not in_work_area(body(0, 0.67, 0.0), lo, hi)
    assert not in_work_area(body(0, 0.60, 0.20), lo, hi, radius=0.62)
    a, b = body(0, 0.60, 0.0), body(1, 0.6325, 0.0)
    push = Push(np.array([0.60, 0.0]), np.array([0.65, 0.0]), z=H - 0.002, carry=0)
    after = simulate([a, b], [push])

    def every_lone_brick(bodies):
        return {x.id for x in bodies}

    out = evaluate([a, b], after, every_lone_brick, lo=lo, hi=hi, lost_weight=10.0)
    assert out.out_of_reach == {1}  # a ends 14 mm inside the far edge, b beyond it
    assert out.moved == {0, 1}
    assert out.score == pytest.approx(len(out.pickable) - 10.0 * len(out.out_of_reach))
