"""The Kinect-class depth noise model (bt_clutter.sim.depth_noise): pure numpy, no simulator."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.perception.cloud import frame_to_points
from bt_clutter.sim.depth_noise import (
    KINECT,
    DepthNoise,
    depth_buffer,
    edge_mask,
    metric_depth,
    model_named,
    noisy_depth,
    noisy_frame,
    shadow_mask,
)

F = 270.0  # image px, about the tabletop camera's (320 x 240, 48 deg vertical)
W, H = 320, 240


def flat(z: float) -> np.ndarray:
    return np.full((H, W), z)


def step_scene(front: float = 0.5, back: float = 0.85, edge: int = 160) -> np.ndarray:
    """A wall at ``back`` with a box at ``front`` covering the columns from ``edge`` on."""
    z = flat(back)
    z[:, edge:] = front
    return z


def test_axial_sigma_is_nguyens_quadratic() -> None:
    assert KINECT.axial_sigma(0.4) == pytest.approx(0.0012)
    assert KINECT.axial_sigma(0.9) == pytest.approx(0.0012 + 0.0019 * 0.25)
    assert KINECT.axial_sigma(1.4) > KINECT.axial_sigma(0.9)


def test_flat_depth_error_grows_with_distance_like_the_model() -> None:
    model = DepthNoise(edge_dropout=0.0, shadows=False)
    stds = []
    for z in (0.6, 0.9, 1.5):
        noisy = noisy_depth(flat(z), F, np.random.default_rng(0), model)
        err = noisy - z
        assert np.isfinite(noisy).all()
        assert abs(err.mean()) < 0.2 * model.axial_sigma(z)  # unbiased
        # Quantisation adds about step / sqrt(12) to the axial sigma.
        step = z * z / (F * (model.sensor_width / W) * model.baseline) * model.disparity_step
        expected = np.hypot(model.axial_sigma(z), step / np.sqrt(12))
        assert err.std() == pytest.approx(expected, rel=0.15)
        stds.append(err.std())
    assert stds[0] < stds[1] < stds[2]


def test_depth_comes_in_disparity_steps_of_an_eighth_sensor_pixel() -> None:
    noisy = noisy_depth(flat(0.9), F, np.random.default_rng(1),
                        DepthNoise(edge_dropout=0.0, shadows=False))
    fb_sensor = F * 2.0 * KINECT.baseline  # the 640-wide sensor's focal length
    eighths = fb_sensor / noisy / KINECT.disparity_step
    assert np.allclose(eighths, np.rint(eighths), atol=1e-6)
    levels = np.unique(np.round(noisy, 6))
    assert 1 < len(levels) < 12  # a few levels about 2.5 mm apart at 0.9 m
    assert np.diff(levels).min() == pytest.approx(0.0025, abs=0.0004)


def test_projector_shadow_is_as_wide_as_the_disparity_difference() -> None:
    z = step_scene(front=0.5, back=0.85, edge=160)
    shadow = shadow_mask(z, F * KINECT.baseline)
    width = F * KINECT.baseline * (1 / 0.5 - 1 / 0.85)  # about 16.7 px
    row = shadow[100]
    assert not row[160:].any()  # the foreground is lit
    assert row[160 - int(width):160].all()
    assert not row[:160 - int(np.ceil(width))].any()
    # The other side of a box (its right edge, towards the projector) casts none.
    z2 = flat(0.85)
    z2[:, :160] = 0.5
    assert not shadow_mask(z2, F * KINECT.baseline).any()


def test_flat_and_slanted_surfaces_cast_no_shadow() -> None:
    slanted = 0.6 + 0.001 * np.arange(W)[None, :].repeat(H, 0)
    assert not shadow_mask(slanted, F * KINECT.baseline).any()
    assert not shadow_mask(slanted[:, ::-1], F * KINECT.baseline).any()
    assert not edge_mask(slanted, F * 2 * KINECT.baseline, KINECT.edge_disparity).any()


def test_missing_pixels_are_nan_along_discontinuities_only() -> None:
    z = step_scene()
    noisy = noisy_depth(z, F, np.random.default_rng(2))
    missing = np.isnan(noisy)
    cols = np.flatnonzero(missing.any(axis=0))
    width = F * KINECT.baseline * (1 / 0.5 - 1 / 0.85)
    assert missing.any()
    assert cols.min() >= 160 - np.ceil(width) and cols.max() <= 160  # shadow + edge pixels
    assert np.isfinite(noisy[:, :140]).all() and np.isfinite(noisy[:, 161:]).all()
    assert missing[:, 160].mean() == pytest.approx(KINECT.edge_dropout, abs=0.1)


def test_nothing_hit_stays_nothing_hit() -> None:
    z = flat(0.9)
    z[:, :50] = np.inf
    noisy = noisy_depth(z, F, np.random.default_rng(3), DepthNoise(edge_dropout=0.0))
    assert np.isinf(noisy[:, :45]).all()
    assert np.isfinite(noisy[:, 55:]).all()


def test_same_generator_state_same_noise_and_fixed_draws() -> None:
    z = step_scene()
    a = noisy_depth(z, F, np.random.default_rng(7))
    b = noisy_depth(z, F, np.random.default_rng(7))
    c = noisy_depth(z, F, np.random.default_rng(8))
    assert np.array_equal(a, b, equal_nan=True)
    assert not np.array_equal(a, c, equal_nan=True)
    # Every frame draws the same number of samples, whatever it shows.
    r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
    noisy_depth(z, F, r1)
    noisy_depth(flat(1.0), F, r2)
    assert r1.random() == r2.random()


def _frame(z: np.ndarray) -> CameraFrame:
    near, far = 0.1, 3.0
    fov = 2 * np.degrees(np.arctan(H / 2 / F))
    t = 1 / np.tan(np.radians(fov) / 2)
    proj = np.array([[t * H / W, 0, 0, 0], [0, t, 0, 0],
                     [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                     [0, 0, -1, 0]])
    return CameraFrame(rgb=np.zeros((H, W, 3), np.uint8),
                       depth_buffer=depth_buffer(z, near, far), view=np.eye(4),
                       projection=proj, near=near, far=far, stamp=0.0)


def test_frame_round_trip_and_perception_drops_missing_pixels() -> None:
    z = step_scene()
    z[:10] = np.inf
    frame = _frame(z)
    assert np.allclose(metric_depth(frame)[10:], z[10:], atol=1e-5)
    assert np.isinf(metric_depth(frame)[:10]).all()
    noisy = noisy_frame(frame, np.random.default_rng(4), KINECT)
    assert noisy.rgb is frame.rgb
    missing = np.isnan(noisy.depth_buffer)
    assert missing.any()
    points, _ = frame_to_points(noisy)
    assert np.isfinite(points).all()
    assert len(points) == int((noisy.depth_buffer < 1.0 - 1e-6).sum())
    nothing_hit = int((noisy.depth_buffer >= 1.0 - 1e-6).sum())
    assert len(points) + int(missing.sum()) + nothing_hit == W * H
    assert W * 10 <= nothing_hit < W * 12  # the lateral noise reads a row or so further
    assert noisy_frame(frame, np.random.default_rng(4), None) is frame


def test_model_names() -> None:
    assert model_named("none") is None
    assert model_named("kinect") is KINECT
    with pytest.raises(ValueError, match="kinect"):
        model_named("kinnect")
