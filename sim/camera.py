"""A simulated RGB-D camera (the thesis' head-mounted Kinect) rendered by pybullet.

The camera renders with pybullet's CPU ``ER_TINY_RENDERER`` (no GUI, no
OpenGL context), so it works headless and deterministically. A render returns
a :class:`~perception.frame.CameraFrame`: what the real sensor gives, nothing
more. The segmentation mask (body ids per pixel) is simulator ground truth and
is only for tests and evaluation::

    cam = Camera(client, **HEAD_CAMERA)
    frame = cam.render(stamp=clock.now)      # perception input
    seg = cam.segmentation()                 # oracle, never for decisions

Matrices are stored row-major so that ``clip = projection @ view @ world_h``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pybullet as p

from bt_clutter.beliefs.frames import CameraFrame

# The head camera over the tabletop (sim/layout.py): the thesis' head-mounted
# Kinect, high above the robot's side of the table (robot base at x = 0.1),
# looking down and slightly towards -Y where the bins stand. At 320x240 and a
# 48 deg vertical field of view it sees the whole table top (x 0.25..0.85,
# y +-0.4), the scene area (x 0.35..0.65, y +-0.2) with >= 8 px per 31.8 mm
# brick side at its far corners (~10 px at its centre), and the row of bins
# beside the -Y edge (y -0.52..-0.40, x 0.14..0.62) with their walls.
HEAD_CAMERA: dict[str, Any] = {
    "eye": (0.20, -0.10, 0.90),
    "target": (0.40, -0.10, 0.0),
    "up": (0.0, 0.0, 1.0),
    "width": 320,
    "height": 240,
    "fov_deg": 48.0,
    "near": 0.1,
    "far": 3.0,
}


def _mat4(flat: Sequence[float]) -> np.ndarray:
    """pybullet's column-major 16-list -> row-major 4x4 array."""
    return np.asarray(flat, dtype=np.float64).reshape(4, 4).T


class Camera:
    """A pinhole RGB-D camera at a fixed pose in one pybullet client."""

    def __init__(
        self,
        client: int,
        eye: Sequence[float] = HEAD_CAMERA["eye"],
        target: Sequence[float] = HEAD_CAMERA["target"],
        up: Sequence[float] = (0.0, 0.0, 1.0),
        width: int = 320,
        height: int = 240,
        fov_deg: float = HEAD_CAMERA["fov_deg"],
        near: float = 0.1,
        far: float = 3.0,
    ) -> None:
        self.client = client
        self.eye = tuple(float(v) for v in eye)
        self.target = tuple(float(v) for v in target)
        self.up = tuple(float(v) for v in up)
        self.width = int(width)
        self.height = int(height)
        self.fov_deg = float(fov_deg)
        self.near = float(near)
        self.far = float(far)
        self._view_flat = p.computeViewMatrix(self.eye, self.target, self.up)
        self._proj_flat = p.computeProjectionMatrixFOV(
            self.fov_deg, self.width / self.height, self.near, self.far
        )
        self.view = _mat4(self._view_flat)
        self.projection = _mat4(self._proj_flat)
        self._clip = self.projection @ self.view
        self._cullable: list[tuple[int, int, list[float]]] = []  # body, link, its colour

    def cull_outside_view(self, body: int) -> None:
        """Leave out of every render the links of ``body`` that lie wholly outside the view.

        The tiny renderer draws every triangle of every body, in view or not, and the
        Panda's meshes cost half of a tabletop render with the arm at home, mostly out
        of view. A link whose bounding box is outside the view frustum adds no pixel, so
        hiding it (alpha 0, which the renderer skips) while rendering leaves the image
        bit-identical (tests/sim/test_camera.py)."""
        shapes = p.getVisualShapeData(body, physicsClientId=self.client)
        per_link: dict[int, list[Any]] = {}
        for shape in shapes:
            per_link.setdefault(int(shape[1]), []).append(shape)
        for link, on_link in per_link.items():
            if len(on_link) == 1:  # one colour to restore per link
                self._cullable.append((body, link, list(on_link[0][7])))

    def _outside(self, body: int, link: int) -> bool:
        lo, hi = p.getAABB(body, link, physicsClientId=self.client)
        corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        x, y, z, w = (corners @ self._clip.T).T
        return bool((x > w).all() or (x < -w).all() or (y > w).all() or (y < -w).all()
                    or (z > w).all() or (z < -w).all())

    def _render(self, segmentation: bool) -> tuple[Any, Any, Any]:
        flags = 0 if segmentation else p.ER_NO_SEGMENTATION_MASK
        hidden = [(b, link, rgba) for b, link, rgba in self._cullable if self._outside(b, link)]
        for b, link, rgba in hidden:
            p.changeVisualShape(b, link, rgbaColor=[*rgba[:3], 0.0], physicsClientId=self.client)
        try:
            _, _, rgba_img, depth, seg = p.getCameraImage(
                self.width,
                self.height,
                viewMatrix=self._view_flat,
                projectionMatrix=self._proj_flat,
                renderer=p.ER_TINY_RENDERER,
                flags=flags,
                physicsClientId=self.client,
            )
        finally:
            for b, link, rgba in hidden:
                p.changeVisualShape(b, link, rgbaColor=rgba, physicsClientId=self.client)
        return rgba_img, depth, seg

    def _frame(self, rgba: Any, depth: Any, stamp: float) -> CameraFrame:
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3]
        dep = np.asarray(depth, dtype=np.float32).reshape(self.height, self.width)
        return CameraFrame(
            rgb=np.ascontiguousarray(rgb),
            depth_buffer=dep,
            view=self.view.copy(),
            projection=self.projection.copy(),
            near=self.near,
            far=self.far,
            stamp=float(stamp),
        )

    def render(self, stamp: float) -> CameraFrame:
        """Render an RGB-D frame (no segmentation mask, for speed)."""
        rgba, depth, _ = self._render(segmentation=False)
        return self._frame(rgba, depth, stamp)

    def render_with_segmentation(self, stamp: float) -> tuple[CameraFrame, np.ndarray]:
        """One render giving the frame and the ground-truth body-id mask (evaluation only)."""
        rgba, depth, seg = self._render(segmentation=True)
        return self._frame(rgba, depth, stamp), self._seg(seg)

    def segmentation(self) -> np.ndarray:
        """(H, W) int array of pybullet body ids, -1 for background. Ground truth only."""
        _, _, seg = self._render(segmentation=True)
        return self._seg(seg)

    def _seg(self, seg: Any) -> np.ndarray:
        return np.asarray(seg, dtype=np.int64).reshape(self.height, self.width)
