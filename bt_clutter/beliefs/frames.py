"""One rendered RGB-D camera frame, as the simulated sensor delivers it.

The tabletop world's camera returns a :class:`CameraFrame`; perception turns
it into a metric point cloud. Matrices are the pybullet/OpenGL ones
(column-major lists converted to 4x4 numpy arrays, row-major, so that
``clip = projection @ view @ world_h``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraFrame:
    rgb: np.ndarray  # (H, W, 3) uint8
    # (H, W) float32, OpenGL depth buffer in [0, 1]: 1 where nothing was hit (far plane),
    # NaN where the sensor gave no measurement (a noisy camera's shadows and dropouts).
    depth_buffer: np.ndarray
    view: np.ndarray  # (4, 4) world -> camera
    projection: np.ndarray  # (4, 4) camera -> clip
    near: float
    far: float
    stamp: float  # simulated time of the render, seconds

    @property
    def width(self) -> int:
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        return int(self.rgb.shape[0])
