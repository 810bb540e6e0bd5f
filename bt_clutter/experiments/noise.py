"""The camera every pybullet experiment sees through: depth noise on by default.

``bt-clutter run`` renders perfect depth unless a tree or ``--world-param
depth_noise=kinect`` asks for noise; the experiments measure on a camera that is not
perfect (:mod:`bt_clutter.sim.depth_noise`, the world parameter ``depth_noise``), and
``--depth-noise none`` turns it off. The choice is part of each sweep's config (the
results header), so a noiseless sweep never resumes a noisy one.
"""

from __future__ import annotations

import argparse

DEFAULT = "kinect"
CHOICES = ("none", "kinect")  # bt_clutter.sim.depth_noise.MODELS (not imported: no pybullet)


def add_argument(parser: argparse.ArgumentParser) -> None:
    """``--depth-noise none|kinect`` (default :data:`DEFAULT`)."""
    parser.add_argument("--depth-noise", choices=CHOICES, default=DEFAULT,
                        help="the camera's depth noise: kinect (a structured-light RGB-D "
                             "camera: axial and lateral noise, disparity steps, projector "
                             "shadows, edge dropout; the default) or none (perfect depth)")
