"""Depth noise in the pybullet worlds: a world parameter, drawn from the run's sensor stream."""

from __future__ import annotations

import numpy as np
import pytest

import bt_clutter.sim.pybullet_world as pybullet_world
from bt_clutter.domain.duplo import BrickSpec
from bt_clutter.perception.cloud import frame_to_points
from bt_clutter.runner import run_tree
from bt_clutter.seeds import SENSOR, Streams
from bt_clutter.shipped import scene_path
from bt_clutter.sim.depth_noise import metric_depth
from bt_clutter.sim.tabletop import TabletopWorld
from bt_clutter.yamlsrc import SourceFileError

pytestmark = pytest.mark.sim

BRICKS = [BrickSpec("2x2", "red", 0.50, 0.00, 0.0096), BrickSpec("2x4", "blue", 0.45, 0.08, 0.0096)]


def test_noisy_observation_keeps_the_truth_render_perfect() -> None:
    with TabletopWorld(BRICKS, depth_noise="kinect", seed=3) as world:
        noisy = world.observe()
        perfect, seg = world.truth_render()
        also_noisy, seg2 = world.observe_with_truth()
    assert np.array_equal(seg, seg2)
    assert np.array_equal(noisy.rgb, perfect.rgb)
    z_noisy, z_true = metric_depth(noisy), metric_depth(perfect)
    assert not np.isnan(z_true).any()
    hit = np.isfinite(z_noisy) & np.isfinite(z_true)
    err = (z_noisy - z_true)[hit]
    assert 0.001 < float(np.median(np.abs(err))) < 0.004  # mm-scale at about 1 m
    assert not np.array_equal(noisy.depth_buffer, also_noisy.depth_buffer, equal_nan=True)
    points, _ = frame_to_points(noisy)
    assert np.isfinite(points).all()


def test_no_noise_is_the_perfect_render() -> None:
    with TabletopWorld(BRICKS) as world:
        frame = world.observe()
        perfect, _ = world.truth_render()
    assert world.depth_noise == "none"
    assert np.array_equal(frame.depth_buffer, perfect.depth_buffer)


def test_the_world_parameter_is_checked() -> None:
    with pytest.raises(SourceFileError, match="did you mean 'kinect'"):
        run_tree("sort", world_params={"depth_noise": "kinnect"}, max_ticks=1)


def _sort(seed: int, frames: list[np.ndarray], **kwargs) -> dict:
    frames.clear()
    summary = run_tree("sort", scene=str(scene_path("cluttered")), seed=seed, max_ticks=40,
                       world_params={"depth_noise": "kinect"}, **kwargs)
    for key in ("wall_time_s", "real_time_factor"):
        summary.pop(key)
        summary["metrics"].pop(key, None)
    return summary


def test_seed_varies_the_noise_and_the_same_seed_gives_the_same_run(
        monkeypatch: pytest.MonkeyPatch) -> None:
    frames: list[np.ndarray] = []
    original = pybullet_world.noisy_frame

    def record(frame, rng, model):
        out = original(frame, rng, model)
        frames.append(out.depth_buffer.copy())
        return out

    monkeypatch.setattr(pybullet_world, "noisy_frame", record)
    a = _sort(0, frames)
    frames_a = list(frames)
    again = _sort(0, frames)
    frames_again = list(frames)
    _sort(5, frames)
    frames_b = list(frames)
    assert frames_a and len(frames_a) == len(frames_again)
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(frames_a, frames_again,
                                                                    strict=True))
    assert again == a  # bit-identical summary (wall-clock fields aside)
    assert not np.array_equal(frames_a[0], frames_b[0], equal_nan=True)
    # The sensor stream is its own: pinned, two seeds see the same first frame's noise.
    _sort(0, frames, pins={SENSOR: 7})
    pinned_0 = frames[0]
    _sort(5, frames, pins={SENSOR: 7})
    assert np.array_equal(pinned_0, frames[0], equal_nan=True)
    assert not np.array_equal(pinned_0, frames_a[0], equal_nan=True)


def test_a_world_built_outside_a_run_draws_from_its_seeds_sensor_stream() -> None:
    with TabletopWorld(BRICKS, depth_noise="kinect", seed=4) as world:
        first = world.observe().depth_buffer
    with TabletopWorld(BRICKS, depth_noise="kinect", seed=4) as world:
        world.seed_sensor(Streams(4).generator(SENSOR))
        assert np.array_equal(world.observe().depth_buffer, first, equal_nan=True)
