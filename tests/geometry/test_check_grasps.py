"""check_grasps (one pass over a brick's grasps) against the per-grasp tests it replaces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bt_clutter.domain.duplo import BRICK_WIDTH
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.geometry.grasp import (
    MARGIN,
    Grasp,
    GraspVerdict,
    check_grasps,
    covered_mask,
    finger_clearance,
    finger_volume_mask,
)

OPENINGS = (0.09, 0.048, 0.042, 0.038, 0.034)  # too wide for the hand ... too narrow


def reference(obstacles: np.ndarray, grasp: Grasp, footprint: tuple[float, float] | None,
              top_z: float | None) -> GraspVerdict:
    """The grasp test written out from its three masks, one grasp at a time."""
    if grasp.opening > PANDA_HAND.max_opening + 1e-9 or grasp.opening < BRICK_WIDTH + 2 * MARGIN:
        return GraspVerdict(grasp, False, "brick too wide")
    inner = BRICK_WIDTH / 2.0
    blocked = finger_volume_mask(obstacles, grasp, PANDA_HAND, inner_half=inner)
    clearance = finger_clearance(obstacles, grasp, PANDA_HAND, inner_half=inner)
    grasp = Grasp(grasp.brick, grasp.xy, grasp.yaw, grasp.tip_z, grasp.opening, clearance,
                  grasp.offset)
    if (footprint is not None and top_z is not None
            and covered_mask(obstacles, grasp.xy, grasp.yaw, footprint, top_z).any()):
        return GraspVerdict(grasp, False, "covered")
    if blocked.any():
        return GraspVerdict(grasp, False, "fingers blocked", int(blocked.sum()))
    return GraspVerdict(grasp, True)


def same(a: GraspVerdict, b: GraspVerdict) -> bool:
    ga, gb = a.grasp, b.grasp
    return ((a.feasible, a.reason, a.blocking) == (b.feasible, b.reason, b.blocking)
            and np.array_equal(ga.xy, gb.xy)
            and (ga.yaw, ga.tip_z, ga.opening, ga.offset, ga.clearance)
            == (gb.yaw, gb.tip_z, gb.opening, gb.offset, gb.clearance))


@pytest.mark.parametrize("seed", range(40))
def test_matches_the_per_grasp_test_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 60))
    centre = np.array([0.5, -0.1]) + rng.normal(0, 0.01, 2)
    pts = np.c_[centre + rng.normal(0, 0.03, (n, 2)), rng.uniform(0.0, 0.05, n)]
    tip = float(rng.uniform(0.0, 0.02))
    # A brick's poses (two yaws, centres along it), each with every opening.
    yaws = [float(y) for y in rng.uniform(-math.pi, math.pi, 2)]
    poses = [(centre + rng.normal(0, 0.005, 2), yaw, off) for yaw in yaws for off in (0.0, 0.016)]
    grasps = [Grasp(3, at, yaw, tip, o, offset=off) for at, yaw, off in poses for o in OPENINGS]
    footprint, top_z = ((0.0318, 0.0318), 0.0192) if seed % 3 else (None, None)
    got = check_grasps(pts, grasps, PANDA_HAND, footprint=footprint, top_z=top_z)
    want = [reference(pts, g, footprint, top_z) for g in grasps]
    assert len(got) == len(want)
    assert all(same(a, b) for a, b in zip(got, want, strict=True))


def test_a_point_beside_the_brick_blocks_only_the_wider_opening() -> None:
    # A point 36.5 mm across the closing axis: inside the 48 mm opening's finger column
    # (24 + 14.3 + 2 mm margin), beyond the 38 mm one's (19 + 14.3 + 2 mm).
    g = [Grasp(0, np.zeros(2), 0.0, 0.004, o) for o in (0.048, 0.038)]
    far = np.array([[0.0, 0.0365, 0.01]])
    verdicts = check_grasps(far, g, PANDA_HAND)
    assert [v.reason for v in verdicts] == ["fingers blocked", ""]
    assert verdicts[1].grasp.clearance == pytest.approx(0.0365 - 0.019 - PANDA_HAND.pad_depth)


def test_grasps_at_different_heights_are_refused() -> None:
    a = Grasp(0, np.zeros(2), 0.0, 0.004, 0.048)
    b = Grasp(0, np.zeros(2), 0.0, 0.006, 0.042)
    with pytest.raises(ValueError, match="fingertip height"):
        check_grasps(np.zeros((0, 3)), [a, b], PANDA_HAND)
