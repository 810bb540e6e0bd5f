"""The head camera renders headless and its matrices project the world as pybullet does."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from bt_clutter.sim.camera import HEAD_CAMERA, Camera

pytestmark = pytest.mark.sim


@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def _box(cid: int, center, half, rgba) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=cid)
    return p.createMultiBody(0, col, vis, center, physicsClientId=cid)


def _pixel(cam: Camera, point) -> tuple[int, int]:
    clip = cam.projection @ cam.view @ np.array([*point, 1.0])
    ndc = clip[:3] / clip[3]
    u = (ndc[0] + 1.0) / 2.0 * cam.width
    v = (1.0 - ndc[1]) / 2.0 * cam.height
    return int(u), int(v)


def test_render_shapes_and_stamp(client):
    cam = Camera(client, **HEAD_CAMERA)
    frame = cam.render(stamp=1.25)
    assert frame.rgb.shape == (240, 320, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth_buffer.shape == (240, 320)
    assert frame.stamp == 1.25 and frame.near == 0.1 and frame.far == 3.0
    # Empty world: everything at the far plane.
    assert np.all(frame.depth_buffer > 0.999)


def test_segmentation_marks_box_where_the_matrices_project_it(client):
    table = _box(client, [0.55, 0.0, -0.02], [0.3, 0.4, 0.02], [0.5, 0.5, 0.5, 1])
    brick = _box(client, [0.5, 0.1, 0.0096], [0.0159, 0.0159, 0.0096], [0.85, 0.1, 0.1, 1])
    cam = Camera(client, **HEAD_CAMERA)
    frame, seg = cam.render_with_segmentation(stamp=0.0)
    assert seg.shape == (240, 320)
    u, v = _pixel(cam, (0.5, 0.1, 0.0192))
    assert seg[v, u] == brick
    assert frame.rgb[v, u, 0] > 150 and frame.rgb[v, u, 2] < 80  # red
    # Whole table top in view: its corners project inside the image.
    for x in (0.26, 0.84):
        for y in (-0.39, 0.39):
            u, v = _pixel(cam, (x, y, 0.0))
            assert 0 <= u < 320 and 0 <= v < 240
            assert seg[v, u] == table
    np.testing.assert_array_equal(cam.segmentation(), seg)


def test_head_camera_resolves_bricks_and_sees_the_bins(client):
    cam = Camera(client, **HEAD_CAMERA)
    side = 0.0318
    for x in (0.35, 0.5, 0.65):  # scene area corners and centre
        for y in (-0.2, 0.0, 0.2):
            o = np.array(_pixel(cam, (x, y, 0.0)))
            for d in ((side, 0.0), (0.0, side)):
                q = np.array(_pixel(cam, (x + d[0], y + d[1], 0.0)))
                assert np.hypot(*(q - o)) >= 7.5
    for x in (0.14, 0.62):  # bin row beside the -Y edge (sim.layout), floor and wall tops
        for y in (-0.52, -0.40):
            for z in (0.0, 0.05):
                u, v = _pixel(cam, (x, y, z))
                assert 0 <= u < 320 and 0 <= v < 240


def test_links_outside_the_view_are_left_out_and_the_image_is_unchanged():
    from bt_clutter.domain.duplo import BrickSpec
    from bt_clutter.sim.tabletop import TabletopWorld

    w = TabletopWorld([BrickSpec("2x2", "red", 0.50, 0.0, 0.0096)], settle_time=0.0)
    try:
        plain = Camera(w.client, **HEAD_CAMERA)  # the same view, nothing culled
        body, cam = w.robot.body, w.camera
        home = w.robot.joint_positions()
        rng = np.random.default_rng(0)
        poses = [home, *(home + rng.normal(0.0, 0.6, 7) for _ in range(5))]

        def pose(q: np.ndarray) -> None:
            for j, v in enumerate(q):
                p.resetJointState(body, j, float(v), physicsClientId=w.client)

        reference = []
        for q in poses:
            pose(q)
            reference.append(plain.render(0.0))
        hidden_somewhere = False
        for q, ref in zip(poses, reference, strict=True):
            pose(q)
            # links the last culled render hid are drawn again
            b = plain.render(0.0)
            assert np.array_equal(b.rgb, ref.rgb) and np.array_equal(b.depth_buffer, ref.depth_buffer)
            hidden_somewhere |= any(cam._outside(bd, link) for bd, link, _ in cam._cullable)
            a = cam.render(0.0)
            assert np.array_equal(a.rgb, ref.rgb) and np.array_equal(a.depth_buffer, ref.depth_buffer)
        assert hidden_somewhere  # the arm at home is mostly out of view
    finally:
        w.close()
