"""The shelf of interactive object search (thesis 3.4), known a priori to the robot.

Frame: the floor is the plane z = 0, X points away from the robot (into the
shelf), the Panda's base stands at the origin facing +X. The shelf's open
front faces the robot; a fixed RGB-D camera above the robot base looks into
it from the front, a little above the support board, so objects hide what
stands behind them and the shelf's top board denies any view from above.

What is known a priori (the thesis: "the approximate size and location of
the shelf need to be known"): :data:`SHELF` (where the shelf stands), the
target's size and colour (:data:`TARGET`, "identified by its size or
colour") and the holding tray beside the shelf (:data:`TRAY`). The simulator
builds the shelf from these figures, perception crops its cloud to the shelf
volume, generators place objects inside it. All lengths in metres.

    >>> round(SHELF.back_x - SHELF.front_x, 2)
    0.3
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ShelfLayout:
    """The shelf's interior: a box open towards -X, standing on its support board."""

    front_x: float = 0.42  # the support board's front edge (objects pulled out stay in reach)
    depth: float = 0.36  # front edge to the back wall
    center_y: float = 0.0
    half_width: float = 0.36  # centre to either side wall: room for the hand's 21 cm
    # housing in front of an object in an outer column, in the second row too (the
    # columns fan out with depth along the camera's rays)
    support_z: float = 0.62  # top surface of the support board (front grasps 5-9 cm above it
    # stay where the Panda reaches a level hand: grasp targets 0.64-0.74 m high)
    clear_height: float = 0.36  # support top to the top board's underside
    board: float = 0.02  # thickness of every board

    @property
    def back_x(self) -> float:
        return self.front_x + self.depth

    @property
    def top_z(self) -> float:
        """Underside of the top board."""
        return self.support_z + self.clear_height

    @property
    def interior_min(self) -> tuple[float, float, float]:
        return (self.front_x, self.center_y - self.half_width, self.support_z)

    @property
    def interior_max(self) -> tuple[float, float, float]:
        return (self.back_x, self.center_y + self.half_width, self.top_z)


@dataclass(frozen=True)
class TargetSpec:
    """The searched object: an upright box of known size and a colour no other object has."""

    size: tuple[float, float, float] = (0.04, 0.04, 0.10)  # x, y, height (Fig. 3.10's salt shaker)
    color_name: str = "red"
    rgb: tuple[float, float, float] = (0.85, 0.10, 0.10)

    @property
    def diagonal(self) -> float:
        """Its footprint's diagonal: its widest extent across fingers at any turn (its
        perceived box, axis-aligned, is wider when it stands turned)."""
        return math.hypot(self.size[0], self.size[1])


@dataclass(frozen=True)
class TrayLayout:
    """A holding tray in front of the shelf's -Y side, level with the support: ``remove``
    puts objects there, ``replace`` takes them back. It stands where the Panda reaches a
    level hand (x 0.28-0.40 m at y -0.40 m) and outside the camera's lines of sight into
    the shelf. Slots are spaced along X."""

    center_x: float = 0.33
    center_y: float = -0.40
    half_x: float = 0.08
    half_y: float = 0.05
    top_z: float = 0.62
    slots: int = 2
    # The hand waits and retreats this far in front of an object on the tray (m): folding
    # the arm home from the pitched front pose keeps it clear of what stands there (from
    # 3 cm in front the fold sweeps the hand through it). Nearer the robot than ~0.2 m
    # (slot 0) the level hand's wrist cannot get there: only the pitched hand serves it.
    retreat: float = 0.10

    def slot_xy(self, index: int) -> tuple[float, float]:
        """Centre of slot ``index`` (0 nearest the robot)."""
        if not 0 <= index < self.slots:
            raise IndexError(f"tray slot {index} (the tray has {self.slots})")
        pitch = 2.0 * self.half_x / self.slots
        return (self.center_x - self.half_x + pitch * (index + 0.5), self.center_y)


SHELF = ShelfLayout()
TARGET = TargetSpec()
TRAY = TrayLayout()
# Where the head camera sits (above the robot base, 19 cm above the support board): scene
# generators line objects up along its rays so that "behind" means hidden from it.
CAMERA_EYE = (0.0, 0.0, SHELF.support_z + 0.19)

# Colours objects are painted in: saturated or neutral, none close to the target's red,
# so that rendered shading keeps the target identifiable by colour alone.
SHELF_COLORS: dict[str, tuple[float, float, float]] = {
    "red": TARGET.rgb,
    "blue": (0.15, 0.30, 0.85),
    "green": (0.15, 0.62, 0.25),
    "yellow": (0.92, 0.82, 0.15),
    "white": (0.90, 0.90, 0.88),
    "purple": (0.50, 0.25, 0.72),
    "cyan": (0.15, 0.70, 0.78),
    "grey": (0.45, 0.45, 0.48),
}


@dataclass(frozen=True)
class ArmBand:
    """Where the arm behind a front hand (the Panda's links 3-6: elbow, forearm) comes
    down among the objects on the support when the hand reaches deep: from the shelf's
    front face to ``behind`` in front of the grasp target, from ``right + right_slope *
    y`` on the -Y side of the grasp's ``y`` to ``left + left_slope * y`` on its +Y side
    (metres). Fitted to the robot's IK postures (ray casts down on its links over grasps
    0.56-0.76 m deep, y -0.27..0.27 m; tests/sim/test_arm_band.py checks the fit), a
    centimetre added: the elbow stands out towards +Y, less so the further the grasp is
    towards +Y. Reaching the second row, it sweeps the front row beside the hand's housing
    (a tea box 13 cm beside a deep target was knocked over by the forearm)."""

    behind: float
    left: float
    left_slope: float = 0.0
    right: float = 0.0
    right_slope: float = 0.0
    # From this y on, the posture's elbow stands out the other way (its IK flips): the
    # two sides swap (None: never).
    mirror_from: float | None = None

    def extents(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """How far the band reaches on the -Y and the +Y side of grasps at ``y`` (m)."""
        right, left = self.right + self.right_slope * y, self.left + self.left_slope * y
        if self.mirror_from is None:
            return right, left
        flip = y >= self.mirror_from
        return np.where(flip, left, right), np.where(flip, right, left)


@dataclass(frozen=True)
class FrontHand:
    """The Panda hand reaching into the shelf along +X, as footprints the planner keeps
    clear (metres, relative to the grasp target; measured on the collision meshes of
    pybullet_data's franka_panda in front poses, a few millimetres added: fingers, hand
    housing and link 7, the wrist). Two of them: :data:`FRONT_HAND`, level (the robot's
    ``approach="front"``), and :data:`PITCHED_HAND`, pointing down (``"front_pitched"``)
    by ``grasp_pitch_deg`` to grasp and ``push_pitch_deg`` to push: level, the Panda's
    wrist hangs 8.8 cm below the gripper axis and its forearm meets the support's front
    edge reaching past the first row; pitched, the wrist rides above the axis, and the
    hand's housing comes nearer the fingers.

    Fingers closing along Y (a grasp): they open to the object's width plus
    ``open_margin``; their pads (``pad_depth`` thick) reach ``finger_reach`` past
    the grasp target, which goes ``grasp_depth`` behind the object's front face, at
    half the object's height within ``min_grasp_height``..``max_grasp_height``
    above the support. The hand's housing (``palm_half_width`` either side)
    starts ``palm_behind`` behind the grasp target, the wrist
    (``wrist_half_width``) ``wrist_behind`` behind it.

    Turned a quarter about the approach axis (a push), ``push_height`` above the
    support, the hand is only ``pusher_half_width`` thick across Y, its closed
    fingers ``pusher_finger_half_width`` (its wrist ``pusher_wrist_half_width``,
    ``pusher_wrist_behind`` behind the grasp target); they push the object's side,
    reaching ``pusher_reach`` past the grasp target, which goes at most
    ``push_depth`` behind the object's front face. The housing reaches
    ``pusher_housing_reach`` past the grasp target at most; its front edge is
    ``pusher_housing_behind`` behind it at its height and leans forward
    ``pusher_lean`` per metre up (the pitch) to ``pusher_housing_top`` above it:
    the push goes only as deep as keeps the housing ``push_margin`` in front of the
    object's face (:func:`~bt_clutter.geometry.shelf.push_depth_for`).
    """

    approach: str = "front"
    grasp_pitch_deg: float = 0.0
    push_pitch_deg: float = 0.0
    pad_depth: float = 0.0143
    finger_clearance: float = 0.006  # kept between a finger and a neighbour
    open_margin: float = 0.012  # opening beyond the object's width
    finger_reach: float = 0.011
    palm_half_width: float = 0.106
    palm_behind: float = 0.035
    wrist_half_width: float = 0.092
    wrist_behind: float = 0.101
    max_opening: float = 0.08
    grasp_depth: float = 0.02
    min_grasp_height: float = 0.05  # the housing clears the support
    max_grasp_height: float = 0.09  # low enough to hold an object steadily
    push_height: float = 0.11  # the turned housing reaches 0.105 below the grasp target
    pusher_half_width: float = 0.036  # the turned hand's housing
    pusher_finger_half_width: float = 0.0125  # the closed fingers, turned (pads 21 mm wide)
    pusher_wrist_half_width: float = 0.048
    pusher_wrist_behind: float = 0.101
    pusher_reach: float = 0.011
    pusher_housing_reach: float = -0.035
    pusher_housing_behind: float = 0.035
    pusher_lean: float = 0.0
    pusher_housing_top: float = 0.12
    push_depth: float = 0.03  # the grasp target at most this far behind a pushed object's face
    push_margin: float = 0.005  # kept between the pushing housing and the object's face
    # Turned about the vertical by this much (deg, + towards +Y): the angled hands come in
    # from the middle towards a side wall (:data:`ANGLED_HANDS`); 0 for the others.
    heading_deg: float = 0.0
    # The arm behind the hand, where it comes down among the objects (None: never): grasping,
    # and turned edge-on to push (its y extents taken either side of the whole push).
    arm: ArmBand | None = None
    pusher_arm: ArmBand | None = None

    @property
    def max_grasp_width(self) -> float:
        """The widest object the fingers open around."""
        return self.max_opening - self.open_margin

    def finger_half_span(self, width: float) -> float:
        """Centre to the outer face of a finger opened around an object ``width`` wide."""
        return min(width + self.open_margin, self.max_opening) / 2.0 + self.pad_depth + (
            self.finger_clearance)


# The level hand's elbow stands out towards +Y for grasps at y < -0.075 m, towards -Y
# beyond (its IK posture flips between); it enters the shelf only past x ~0.58 m.
FRONT_HAND = FrontHand(arm=ArmBand(behind=0.15, left=0.165, right=0.05, mirror_from=-0.075),
                       pusher_arm=ArmBand(behind=0.15, left=0.17, right=0.05))
# Pitched down 35 deg to grasp (the housing's lowest front edge 9 mm behind the grasp target,
# the fingertips 18 mm past it, the wrist 29 mm behind) and 20 deg to push (the turned
# housing's bottom 8.6 cm below the grasp target, its top 4 mm past it, leaning tan 20 deg).
PITCHED_HAND = FrontHand(
    approach="front_pitched", grasp_pitch_deg=35.0, push_pitch_deg=20.0, finger_reach=0.018,
    palm_behind=0.009, wrist_behind=0.029, push_height=0.105, pusher_wrist_behind=0.072,
    pusher_reach=0.021, pusher_housing_reach=0.004, pusher_lean=0.364,
    arm=ArmBand(behind=0.13, left=0.135, left_slope=-0.22, right=0.07, right_slope=0.15),
    pusher_arm=ArmBand(behind=0.15, left=0.13, left_slope=-0.28, right=0.07, right_slope=0.22))
# The pitched hand turned ANGLED_HEADING_DEG about the vertical, coming in from the middle
# towards the nearer side wall: straight in, the 21 cm housing meets a side wall beside an
# outer column's first row; angled, it stays clear of it to the second row (x ~0.73 m at
# |y| ~0.275 m, the robot's IK among the boards). Grasps only (no angled push); the fingers
# close across the object turned (its extent across them: ``angled_width``).
ANGLED_HEADING_DEG = 33.0
ANGLED_LEFT_HAND = dataclasses.replace(
    PITCHED_HAND, approach="front_angled_left", heading_deg=ANGLED_HEADING_DEG,
    arm=ArmBand(behind=0.10, left=0.07, left_slope=-0.1, right=0.18))
ANGLED_RIGHT_HAND = dataclasses.replace(
    PITCHED_HAND, approach="front_angled_right", heading_deg=-ANGLED_HEADING_DEG,
    arm=ArmBand(behind=0.08, left=0.19, left_slope=-0.15, right=0.02))
ANGLED_HANDS = (ANGLED_LEFT_HAND, ANGLED_RIGHT_HAND)


def angled_width(depth: float, width: float, heading_deg: float) -> float:
    """An upright box's extent across the fingers of a hand turned ``heading_deg``."""
    a = math.radians(abs(heading_deg))
    return width * math.cos(a) + depth * math.sin(a)
