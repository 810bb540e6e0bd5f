"""Gripper geometry that planning needs: where the fingertips are, how wide they open.

Primitives plan hand poses for a particular gripper without a simulator, so
its geometry is shared data rather than a simulator constant: the pybullet
Panda is built from :data:`PANDA_HAND`, exposes it as ``robot.gripper`` (see
:mod:`bt_clutter.contracts`), and the ``panda.*`` primitives plan with it.

    >>> round(PANDA_HAND.max_opening, 3)
    0.08
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GripperGeometry:
    """A parallel two-finger gripper, metres, in its grasp-target frame."""

    fingertip_below_target: float  # fingertips reach this far below the grasp target point
    finger_travel: float  # each finger opens 0..finger_travel from the centre
    pad_width: float  # finger pad width, along the closing fingers' faces
    pad_depth: float  # finger pad thickness, along the closing direction
    pad_height: float  # finger pad length, along the approach axis

    @property
    def max_opening(self) -> float:
        """Widest gap between the fingers' inner faces."""
        return 2.0 * self.finger_travel

    @property
    def pusher_half(self) -> float:
        """Half thickness of the closed finger pair along a push (across its pads)."""
        return self.pad_width / 2.0


# The Franka Hand as pybullet_data's franka_panda/panda.urdf models it: fingers 9/10
# travel 0-40 mm each (datasheet: 80 mm stroke). Finger joints sit 58.4 mm below the
# hand and the grasp-target link 11 105 mm below it; the finger collision mesh
# (meshes/collision/finger.obj) is 53.8 mm long, so the fingertips reach 7.2 mm
# below the grasp target. The mesh is 21 mm wide at its widest (used for pushes:
# the conservative width) and its pad, the 34 mm nearest the tip, is 14.3 mm thick.
PANDA_HAND = GripperGeometry(
    fingertip_below_target=0.0072,
    finger_travel=0.04,
    pad_width=0.021,
    pad_depth=0.0143,
    pad_height=0.034,
)
