"""The pybullet experiments see through a noisy camera by default; --depth-noise none is perfect."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from bt_clutter.experiments import contextual, contextual_shelf, noise, perception, shelf, sorting


@pytest.mark.parametrize("module", [sorting, perception, shelf, contextual])
def test_every_pybullet_experiment_takes_depth_noise_kinect_by_default(module) -> None:
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)
    flag = "shelf_depth_noise" if module is contextual else "depth_noise"
    option = "--shelf-depth-noise" if module is contextual else "--depth-noise"
    assert getattr(parser.parse_args([]), flag) == noise.DEFAULT == "kinect"
    assert getattr(parser.parse_args([option, "none"]), flag) == "none"
    with pytest.raises(SystemExit):
        parser.parse_args([option, "kinnect"])


def test_jobs_carry_the_world_parameter(tmp_path: Path) -> None:
    jobs = sorting.make_jobs({"efficient": "sort"}, [276.5], 6, 1, 0, "color", None, tmp_path)
    assert all(j.world_params == {"depth_noise": "kinect"} for j in jobs)
    jobs = sorting.make_jobs({"efficient": "sort"}, [276.5], 6, 1, 0, "color", None, tmp_path,
                             depth_noise="none")
    assert all(j.world_params == {"depth_noise": "none"} for j in jobs)
    assert sorting.sweep_config({"e": "sort"}, [276.5], 6, 1, 0, "color", None)["depth_noise"] \
        == "kinect"
    assert all(j.world_params["depth_noise"] == "none"
               for j in perception.make_jobs(0, depth_noise="none"))
    assert all(j.world_params["depth_noise"] == "kinect"
               for j in shelf.make_jobs([4], [1], 1, ["adaptive"], 0))
    assert all(s.job.world_params["depth_noise"] == "none"
               for s in contextual_shelf.searches(1, 0, depth_noise="none"))
