"""A remove with an angled front hand: the pitched hand turned about the vertical towards
the nearer side wall (:data:`~bt_clutter.domain.shelf.ANGLED_HANDS`), for an object in an
outer column's second row, where the straight hands' 21 cm housing meets the side wall.

The hand comes in from the middle along its heading (a straight line from in front of the
shelf to the grasp), closes, lifts and pulls the object back out along the same line;
in front of the shelf it turns straight (joint space, the held object clear of the
shelf's front edge) and the pitched hand's tray leg puts it down. Every pose and line is
checked before the arm moves. The planner picks this hand with the same model
(:func:`~bt_clutter.geometry.shelf_moves.move_path`'s remove hands, the reach model's
``angled_grasp_x``).
"""

from __future__ import annotations

import math

import numpy as np

from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.shelf import ANGLED_HANDS, PITCHED_HAND, SHELF, FrontHand, ShelfLayout
from bt_clutter.primitive import Execution, FailureReason, PrimitiveFailure
from bt_clutter.primitives._common import retreat
from bt_clutter.primitives._shelf import (
    OUTSIDE_MARGIN,
    FrontGrasp,
    as_shelf_failure,
    carry,
    require_front_reachable,
)

ANGLED = {hand.approach: hand for hand in ANGLED_HANDS}


def angled_hand_for(y: float, layout: ShelfLayout = SHELF) -> FrontHand:
    """The angled hand of an object at lateral offset ``y``: the one turned towards the
    nearer side wall."""
    return ANGLED_HANDS[0] if y >= layout.center_y else ANGLED_HANDS[1]


def angled_lines(hand: FrontHand, src: FrontGrasp, lift: float,
                 layout: ShelfLayout = SHELF) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(outside, grasp, pulled out): the hand in front of the shelf on its line to the
    grasp, the grasp, and the lifted grasp back out on that line (the object's back in
    front of the shelf)."""
    heading = math.radians(hand.heading_deg)
    d = np.array([math.cos(heading), math.sin(heading), 0.0])
    grasp = src.point()
    x_out = layout.front_x - OUTSIDE_MARGIN
    outside = grasp - d * (grasp[0] - x_out) / d[0]
    out = outside + np.array([0.0, 0.0, lift])
    return outside, grasp, out


def angled_remove(robot: ArmRobot, approach: str, src: FrontGrasp, width: float,
                  tray_poses: list[tuple[str, np.ndarray, float]], lift: float,
                  speed: float, slow: float, empty_width: float, what: str) -> Execution:
    """Pick ``src`` with the angled hand ``approach`` (opened around ``width``, its extent
    across the fingers) and put it on the tray along ``tray_poses`` (in front of the slot,
    the slot; lifted) with the pitched hand; returns the sensed grasp width."""
    hand = ANGLED[approach]
    outside, grasp, out = angled_lines(hand, src, lift)
    pitched = PITCHED_HAND.approach
    require_front_reachable(robot, [("the angled pre-grasp pose", outside, 0.0),
                                    ("the angled grasp", grasp, 0.0),
                                    ("the angled pulled-out pose", out, 0.0)], approach)
    require_front_reachable(robot, tray_poses, pitched)
    robot.check_lines(outside, [([grasp], 0.0), ([grasp + [0.0, 0.0, lift], out], 0.0)],
                      approach=approach)
    robot.check_lines(tray_poses[0][1], [([p for _, p, _ in tray_poses[1:]], 0.0)],
                      approach=pitched)
    try:
        yield from robot.open_gripper(min(width + hand.open_margin, hand.max_opening))
        yield from robot.transit_to(outside, 0.0, approach=approach)
        yield from robot.move_to(grasp, 0.0, slow, approach=approach)
        yield from robot.close_gripper(grasp=True)
        sensed = float(robot.gripper_width())
        if sensed < empty_width:
            raise PrimitiveFailure(FailureReason.EMPTY_GRASP, f"{what}: the gripper closed on nothing")
        yield from carry(robot, robot.move_through([grasp + [0.0, 0.0, lift], out], 0.0, slow,
                                                   approach=approach), empty_width, what)
        front, slot = tray_poses[0][1], tray_poses[1][1]
        yield from carry(robot, robot.transit_to(front, 0.0, approach=pitched), empty_width, what)
        yield from carry(robot, robot.move_through([slot, slot - [0.0, 0.0, lift - 0.002]], 0.0,
                                                   slow, approach=pitched), empty_width, what)
        yield from robot.open_gripper(min(sensed + hand.open_margin * 2, hand.max_opening))
        yield from robot.wait(0.2)
        yield from robot.move_to(front - [0.0, 0.0, lift], 0.0, slow, approach=pitched)
    except PrimitiveFailure as failure:
        yield from _retreat_angled(robot, approach, grasp, outside)
        raise as_shelf_failure(failure) from None
    return sensed


def _retreat_angled(robot: ArmRobot, approach: str, grasp: np.ndarray,
                    outside: np.ndarray) -> Execution:
    """Best effort after a failure: open, back out along the line if in the shelf, home."""
    try:
        yield from robot.open_gripper()
        pos, _ = robot.ee_pose(approach)
        if pos[0] > outside[0] + 0.01:
            yield from robot.move_to(outside + [0.0, 0.0, pos[2] - outside[2]], 0.0, 0.08,
                                     approach=approach)
    except PrimitiveFailure:
        pass
    yield from retreat(robot, unless_home=False)
