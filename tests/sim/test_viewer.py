"""What a tabletop recording holds for a viewer: arm, camera in 3D, truth, layouts."""

from __future__ import annotations

import numpy as np
import pytest
from rerun.chunk import RrdReader

from bt_clutter.domain.duplo import BrickSpec
from bt_clutter.recording import Recorder
from bt_clutter.sim.tabletop import TabletopWorld

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world():
    w = TabletopWorld([BrickSpec("2x2", "red", 0.5, 0.0, 0.0096),
                       BrickSpec("2x4", "blue", 0.55, 0.1, 0.0096)])
    yield w
    w.close()


def entities(path) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        out.setdefault(str(chunk.entity_path), []).extend(
            str(c) for c in getattr(chunk, "component_names", lambda: [])() or [])
    return out


def test_the_world_logs_its_arm_camera_environment_and_grasp_truth(world, tmp_path):
    rrd = tmp_path / "w.rrd"
    recorder = Recorder(rrd)
    recorder.stream.send_blueprint(world.blueprint())
    recorder.set_time(1, 0.0)
    world.grasp_log.append({"time": 1.5, "kind": "double", "bricks": [0, 1]})
    world.log_to(recorder)
    recorder.close()
    logged = entities(rrd)
    links = {p for p in logged if p.startswith("/world/arm/")}
    assert {"/world/arm/panda_link0", "/world/arm/panda_link7", "/world/arm/panda_hand",
            "/world/arm/panda_leftfinger/mesh", "/world/arm/panda_rightfinger"} <= links
    assert {"/world/camera", "/world/camera/rgb", "/world/table", "/world/bins",
            "/world/truth/bricks", "/world/truth/grasps", "/robot/joints",
            "/robot/gripper_width"} <= set(logged)
    assert RrdReader(str(rrd)).blueprints()  # the layout travels with the recording


def test_progress_reports_the_task_without_touching_it(world):
    assert world.progress() == "sorted 0/2, failures 0"


def test_layouts_build():
    from bt_clutter.recording import default_blueprint
    from bt_clutter.sim.blueprints import grid_blueprint, tabletop_blueprint

    for blueprint in (tabletop_blueprint(), grid_blueprint(), default_blueprint()):
        assert type(blueprint).__name__ == "Blueprint"


def test_obj_meshes_are_read_whole():
    import pybullet_data

    from bt_clutter.sim.viewer import read_obj

    vertices, triangles = read_obj(f"{pybullet_data.getDataPath()}/franka_panda/meshes/"
                                   "collision/link5.obj")
    assert vertices.shape == (900, 3) and triangles.shape == (300, 3)
    assert triangles.max() < len(vertices) and np.isfinite(vertices).all()


def test_labels_show_on_hover_only(world, tmp_path):
    rrd = tmp_path / "labels.rrd"
    recorder = Recorder(rrd)
    recorder.set_time(1, 0.0)
    world.log_to(recorder)
    recorder.close()
    flags = [value for chunk in RrdReader(str(rrd)).stream().to_chunks()
             if str(chunk.entity_path) in ("/world/truth/bricks", "/world/bins")
             for value in chunk.to_record_batch().column("Boxes3D:show_labels").to_pylist()]
    assert len(flags) == 2 and all(flag == [False] for flag in flags)
