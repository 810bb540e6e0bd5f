"""Depth unprojection recovers the rendered surfaces to sub-millimetre accuracy."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from bt_clutter.perception.cloud import frame_to_points, pixel_indices, points_to_pixels
from bt_clutter.sim.camera import HEAD_CAMERA, Camera

pytestmark = pytest.mark.sim


@pytest.fixture()
def box_frame():
    cid = p.connect(p.DIRECT)
    half = np.array([0.05, 0.03, 0.02])
    center = np.array([0.5, 0.05, 0.02])
    yaw = 0.3
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half.tolist(), physicsClientId=cid)
    quat = p.getQuaternionFromEuler([0, 0, yaw])
    p.createMultiBody(0, -1, vis, center.tolist(), quat, physicsClientId=cid)
    cam = Camera(cid, **HEAD_CAMERA)
    frame, seg = cam.render_with_segmentation(0.0)
    p.disconnect(cid)
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    return frame, seg, center, half, rot


def test_points_lie_on_the_box_faces(box_frame):
    frame, seg, center, half, rot = box_frame
    points, colors = frame_to_points(frame)
    assert len(points) == int((seg >= 0).sum()) > 300  # background (far plane) dropped
    assert colors.shape == points.shape and colors.min() >= 0 and colors.max() <= 1
    local = (points - center) @ rot
    outside = np.abs(local) - half
    assert outside.max() < 0.002  # nothing outside the box
    face_distance = np.min(np.abs(outside), axis=1)
    assert face_distance.max() < 0.002  # every point on some face
    # The top face is seen: points at its height cover most of it.
    top = local[np.abs(local[:, 2] - half[2]) < 1e-3]
    assert np.ptp(top[:, 0]) > 1.8 * half[0] and np.ptp(top[:, 1]) > 1.8 * half[1]


def test_points_map_back_to_their_pixels(box_frame):
    frame, *_ = box_frame
    points, _ = frame_to_points(frame)
    u, v = points_to_pixels(frame, points)
    np.testing.assert_array_equal(v * frame.width + u, pixel_indices(frame))


def test_mask_restricts_pixels(box_frame):
    frame, *_ = box_frame
    cols = np.flatnonzero((frame.depth_buffer < 0.999).any(axis=0))
    mask = np.zeros((frame.height, frame.width), dtype=bool)
    mask[:, : int(np.median(cols))] = True  # left part of the box only
    all_points, _ = frame_to_points(frame)
    half_points, _ = frame_to_points(frame, mask)
    assert 0 < len(half_points) < len(all_points)
