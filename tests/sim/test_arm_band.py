"""The arm bands of the shelf's hands (domain.shelf.ArmBand) against the robot's own IK:
wherever the Panda's links 3-6 come down among the objects (ray casts up from the support
onto its kinematic copy), the hand's footprints (grasp_rects: fingers, housing, wrist and
the arm band) cover it, for grasps into the second row."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from bt_clutter.domain.shelf import ANGLED_HANDS, FRONT_HAND, PITCHED_HAND, FrontHand
from bt_clutter.geometry.shelf import grasp_rects, push_rects, rects_overlap
from bt_clutter.sim.shelf import ShelfWorld
from bt_clutter.sim.shelf_scenes import make_object, make_target

pytestmark = pytest.mark.sim

ARM_LINKS = {2, 3, 4, 5}  # panda_link3..panda_link6: upper arm, elbow, forearm
HEIGHT = 0.30  # above the support: taller than any object on it
CELL = 0.01


@pytest.fixture(scope="module")
def world() -> ShelfWorld:
    w = ShelfWorld([make_object("can", "green", 0.50, -0.30), make_target(0.50, 0.30)])
    yield w
    w.close()


def arm_columns(world: ShelfWorld, pos: tuple[float, float, float], yaw: float,
                approach: str) -> np.ndarray | None:
    """(k, 2) centres of the 1 cm columns inside the shelf where the arm's links come down
    below HEIGHT above the support at the IK posture for the hand pose; None: no IK."""
    robot, layout = world.robot, world.layout
    q = robot.solve_ik(pos, yaw=yaw, approach=approach)
    if q is None:
        return None
    robot._shadow_set(np.asarray(q, dtype=float))
    xs = np.arange(layout.front_x + CELL / 2, layout.back_x, CELL)
    ys = np.arange(layout.center_y - layout.half_width + CELL / 2,
                   layout.center_y + layout.half_width, CELL)
    gx, gy = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    z0, z1 = layout.support_z + 0.005, layout.support_z + HEIGHT
    hits = p.rayTestBatch([[x, y, z0] for x, y in zip(gx, gy, strict=True)],
                          [[x, y, z1] for x, y in zip(gx, gy, strict=True)],
                          physicsClientId=robot._shadow)
    arm = np.array([h[0] == robot._shadow_body and h[1] in ARM_LINKS for h in hits])
    return np.stack([gx[arm], gy[arm]], axis=1)


def uncovered(columns: np.ndarray, rects: np.ndarray) -> int:
    """How many columns (their 1 cm cells shrunk by 2 mm) no rectangle covers."""
    m = CELL / 2 - 0.002
    cells = np.stack([columns[:, 0] - m, columns[:, 1] - m, columns[:, 0] + m,
                      columns[:, 1] + m], axis=1)
    return int((~rects_overlap(cells, rects).any(axis=1)).sum())


@pytest.mark.parametrize("hand", [FRONT_HAND, PITCHED_HAND, *ANGLED_HANDS],
                         ids=lambda h: h.approach)
def test_grasp_footprints_cover_the_arm(world: ShelfWorld, hand: FrontHand) -> None:
    layout = world.layout
    inside = (layout.center_y - layout.half_width, layout.center_y + layout.half_width,
              layout.back_x)
    postures = 0
    for x in (0.62, 0.70, 0.76):
        for y in (-0.22, -0.10, 0.0, 0.10, 0.22):
            cols = arm_columns(world, (x, y, layout.support_z + 0.05), 0.0, hand.approach)
            if cols is None:
                continue
            postures += 1
            rects = grasp_rects(hand, layout.front_x, x, y, 0.05, inside=inside)
            assert uncovered(cols, rects) == 0, (hand.approach, x, y)
    assert postures >= 3


@pytest.mark.parametrize("hand", [FRONT_HAND, PITCHED_HAND], ids=lambda h: h.approach)
def test_push_footprints_cover_the_arm(world: ShelfWorld, hand: FrontHand) -> None:
    layout = world.layout
    postures = 0
    for x in (0.62, 0.68, 0.72):
        for y in (-0.15, 0.0, 0.15):
            cols = arm_columns(world, (x, y, layout.support_z + hand.push_height), math.pi / 2,
                               hand.approach)
            if cols is None:
                continue
            postures += 1
            assert uncovered(cols, push_rects(hand, layout.front_x, x, y, y)) == 0, (x, y)
    assert postures >= 3


def test_the_arm_band_is_no_wider_than_the_arm_needs() -> None:
    """Beside the housing, the pitched hand's band reaches the +Y side only (the elbow)."""
    rects = grasp_rects(PITCHED_HAND, 0.42, 0.74, -0.09, 0.05)
    arm = rects[-1]
    assert arm[0] == pytest.approx(0.42) and arm[2] == pytest.approx(0.61)
    housing = rects[1]
    assert arm[3] > housing[3] + 0.03  # the elbow stands out towards +Y
    assert arm[1] > housing[1]  # and not towards -Y
    shallow = grasp_rects(PITCHED_HAND, 0.42, 0.54, -0.09, 0.05)
    assert len(shallow) == 3  # the arm stays in front of the shelf
