"""Depth-camera noise of a structured-light RGB-D sensor (Kinect-class), applied to rendered depth.

pybullet renders perfect depth; the thesis' robot saw its scenes through a head-mounted
Kinect. :func:`noisy_depth` turns a perfect metric depth image into what such a camera
gives, from a seeded generator (the run's ``sensor`` stream, :mod:`bt_clutter.seeds`), so
the same seed gives the same noise::

    z = metric_depth(frame)                                     # (H, W) m, inf: nothing hit
    noisy = noisy_depth(z, focal_px=269.5, rng=rng, model=KINECT)  # NaN: no measurement
    frame = noisy_frame(frame, rng, KINECT)                     # the same on a CameraFrame

The model, in the order it is applied (``u`` is the image column, the baseline's axis):

1. **Lateral noise** (Nguyen, Izadi & Lovell 2012, "Modeling Kinect sensor noise for
   improved 3D reconstruction and tracking", 3DIMPVT, eq. 2): each pixel reads the depth
   of a neighbour displaced by Gaussian offsets of ``lateral_sigma`` = 0.8 sensor pixels
   (their sigma_L at incidence angles below 60 deg), rounded to whole pixels: object
   boundaries come out ragged, flat surfaces are unchanged.
2. **Axial noise** (Nguyen et al. 2012, eq. 1): Gaussian with
   ``sigma_z(z) = 0.0012 + 0.0019 (z - 0.4)^2`` m (1.7 mm at 0.9 m, 2.7 mm at 1.2 m).
3. **Disparity quantisation** (Khoshelham & Oude Elberink 2012, "Accuracy and resolution
   of Kinect depth data for indoor mapping applications", Sensors 12(2): 1437-1454): the
   Kinect measures disparity ``d = f b / z`` in steps of 1/8 pixel, with baseline ``b`` =
   0.075 m, so depth comes in steps of ``z^2 / (8 f b)`` (2.5 mm at 0.9 m for the tabletop
   camera). ``f`` is the sensor's: the rendered camera's focal length scaled to the
   Kinect's 640-pixel-wide disparity image (``sensor_width``); a 320 x 240 render is the
   Kinect's QVGA stream, whose disparity is still computed at 640 x 480.
4. **Projector shadows**: a structured-light camera measures only surfaces its projector
   also lights. The projector sits ``b`` beside the camera (towards +u); background just
   left of a foreground edge is hidden from it, over ``f b (1/z_front - 1/z_back)`` pixels
   (about 12 px behind a front-row object on the shelf, under 1 px for a brick on the
   table): no measurement there. Computed exactly from the perfect depth: a pixel is in
   shadow when a pixel to its right projects at or left of it in the projector's image.
5. **Edge dropout**: where the disparity jumps by more than ``edge_disparity`` (1 sensor
   pixel: 2.5 cm of depth at 0.9 m, 7 mm at 0.5 m) between 4-neighbours, the correlation
   window straddles two surfaces and often finds no match; such pixels are invalid with
   probability ``edge_dropout`` (0.5; our choice, matching the ragged 1-2 px of missing
   depth along Kinect object boundaries).

Missing measurements (shadows, dropout) are NaN in the depth (and in the frame's depth
buffer): perception takes NaN as "no measurement" -- no point in the cloud, and no
free space carved along its ray (:mod:`bt_clutter.perception.voxels`) -- unlike the far
plane (nothing hit), which stays as rendered. Every frame draws the same number of
samples whatever it shows, so one frame's content does not shift the next frame's noise.
Not modelled: noise correlated over the correlation window, the angle term of sigma_z,
the near limit (0.4-0.5 m) and IR-absorbing surfaces.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from bt_clutter.beliefs.frames import CameraFrame


@dataclass(frozen=True)
class DepthNoise:
    """Parameters of the structured-light model (see the module docstring); lengths in m,
    pixel quantities in the sensor's pixels (``sensor_width`` wide)."""

    baseline: float = 0.075  # projector to IR camera (Khoshelham & Oude Elberink 2012)
    sensor_width: int = 640  # width of the disparity image the sensor computes
    disparity_step: float = 1.0 / 8.0  # sensor px (Khoshelham & Oude Elberink 2012)
    lateral_sigma: float = 0.8  # sensor px (Nguyen et al. 2012)
    axial_a: float = 0.0012  # sigma_z = a + b (z - z0)^2 (Nguyen et al. 2012)
    axial_b: float = 0.0019
    axial_z0: float = 0.4
    edge_disparity: float = 1.0  # sensor px of disparity jump that makes an edge
    edge_dropout: float = 0.5  # probability an edge pixel has no measurement
    shadows: bool = True  # projector shadows

    def axial_sigma(self, z: np.ndarray) -> np.ndarray:
        """Standard deviation (m) of the depth at distance ``z`` (m) along the axis."""
        return self.axial_a + self.axial_b * (np.asarray(z) - self.axial_z0) ** 2


KINECT = DepthNoise()
# The world parameter ``depth_noise``: the name of a model (none: perfect depth).
MODELS: dict[str, DepthNoise | None] = {"none": None, "kinect": KINECT}


def model_named(name: str) -> DepthNoise | None:
    """The model called ``name`` (:data:`MODELS`); ValueError naming the choices."""
    if name not in MODELS:
        raise ValueError(f"unknown depth noise {name!r}; expected one of {', '.join(MODELS)}")
    return MODELS[name]


def shadow_mask(z: np.ndarray, disparity_per_m: float) -> np.ndarray:
    """(H, W) bool: pixels the projector (``b`` to the camera's +u side) does not light.

    ``disparity_per_m`` is ``f b`` in image pixels times metres, so ``f b / z`` is a
    pixel's disparity. The projector sees pixel ``u`` at ``u - f b / z``; a pixel is in
    shadow when some pixel right of it lands at or left of that (it is in front)."""
    h, w = z.shape
    d = np.where(np.isfinite(z), disparity_per_m / np.where(np.isfinite(z), z, 1.0), 0.0)
    u_proj = np.arange(w, dtype=np.float64)[None, :] - d
    right_min = np.minimum.accumulate(u_proj[:, ::-1], axis=1)[:, ::-1]
    beyond = np.full((h, w), np.inf)
    beyond[:, :-1] = right_min[:, 1:]
    return (beyond < u_proj - 1e-9) & np.isfinite(z)


def edge_mask(z: np.ndarray, disparity_per_m: float, jump: float) -> np.ndarray:
    """(H, W) bool: pixels whose disparity differs from a 4-neighbour's by more than
    ``jump`` pixels (a pixel next to one where nothing was hit counts as an edge)."""
    d = np.where(np.isfinite(z), disparity_per_m / np.where(np.isfinite(z), z, 1.0), 0.0)
    edge = np.zeros(z.shape, dtype=bool)
    dv = np.abs(np.diff(d, axis=0)) > jump
    du = np.abs(np.diff(d, axis=1)) > jump
    edge[1:] |= dv
    edge[:-1] |= dv
    edge[:, 1:] |= du
    edge[:, :-1] |= du
    return edge & np.isfinite(z)


def noisy_depth(z: np.ndarray, focal_px: float, rng: np.random.Generator,
                model: DepthNoise = KINECT) -> np.ndarray:
    """(H, W) metric depth as the sensor measures it: ``z`` (H, W) metres along the optical
    axis, ``inf`` where nothing was hit, seen by a pinhole of ``focal_px`` image pixels.

    Returns float64 metres: ``inf`` where nothing was hit (as rendered), NaN where the
    sensor gives no measurement. Draws exactly ``4 H W`` samples from ``rng``."""
    z = np.asarray(z, dtype=np.float64)
    h, w = z.shape
    scale = w / model.sensor_width  # image pixels per sensor pixel
    fb_image = focal_px * model.baseline  # disparity (image px) times depth (m)
    fb_sensor = fb_image / scale
    # 1. lateral: read a neighbour's depth (draws 2 H W)
    sigma = model.lateral_sigma * scale
    dv = np.rint(rng.normal(0.0, sigma, (h, w))).astype(np.int64)
    du = np.rint(rng.normal(0.0, sigma, (h, w))).astype(np.int64)
    vi = np.clip(np.arange(h)[:, None] + dv, 0, h - 1)
    ui = np.clip(np.arange(w)[None, :] + du, 0, w - 1)
    zl = z[vi, ui]
    hit = np.isfinite(zl)
    # 2. axial (draws H W)
    zn = zl + rng.normal(0.0, 1.0, (h, w)) * np.where(hit, model.axial_sigma(np.where(hit, zl, 1.0)), 0.0)
    # 3. disparity quantisation, in the sensor's pixels
    disparity = fb_sensor / np.where(hit, np.maximum(zn, 1e-3), 1.0)
    steps = np.maximum(np.rint(disparity / model.disparity_step), 1.0)
    out = np.where(hit, fb_sensor / (steps * model.disparity_step), np.inf)
    # 4. and 5. missing measurements (draws H W)
    missing = rng.random((h, w)) < model.edge_dropout
    missing &= edge_mask(z, fb_sensor, model.edge_disparity)
    if model.shadows:
        missing |= shadow_mask(z, fb_image)
    out[missing & hit] = np.nan
    return out


def focal_length_px(frame: CameraFrame) -> float:
    """The camera's focal length in image pixels (square pixels: from the vertical field)."""
    return float(frame.projection[1, 1]) * frame.height / 2.0


def metric_depth(frame: CameraFrame) -> np.ndarray:
    """(H, W) float64 depth along the optical axis, m: ``inf`` at the far plane (nothing
    hit), NaN where the sensor gave no measurement."""
    d = np.asarray(frame.depth_buffer, dtype=np.float64)
    z = frame.far * frame.near / (frame.far - (frame.far - frame.near) * d)
    return np.where(d >= 1.0 - 1e-6, np.inf, z)


def depth_buffer(z: np.ndarray, near: float, far: float) -> np.ndarray:
    """Metric depth -> (H, W) float32 OpenGL depth buffer (1.0 for ``inf``, NaN kept);
    depths beyond the clip planes are clamped to them."""
    zc = np.clip(z, near, far)
    d = (far - far * near / zc) / (far - near)
    d = np.where(np.isinf(z), 1.0, d)
    return d.astype(np.float32)


def noisy_frame(frame: CameraFrame, rng: np.random.Generator,
                model: DepthNoise | None = KINECT) -> CameraFrame:
    """``frame`` with the sensor's depth (the RGB image is unchanged); ``model=None``
    returns it as it is (and draws nothing)."""
    if model is None:
        return frame
    z = noisy_depth(metric_depth(frame), focal_length_px(frame), rng, model)
    return replace(frame, depth_buffer=depth_buffer(z, frame.near, frame.far))


__all__ = ["KINECT", "MODELS", "DepthNoise", "depth_buffer", "edge_mask", "focal_length_px",
           "metric_depth", "model_named", "noisy_depth", "noisy_frame", "shadow_mask"]
