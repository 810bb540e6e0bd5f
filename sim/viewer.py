"""What the simulated worlds show in the rerun viewer: the arm, the camera, the layouts.

* :func:`log_arm` — the Panda's links as meshes (pybullet_data's collision meshes,
  logged once) placed every tick from the links' poses, its joint positions and
  its sensed gripper width (``robot/joints``, ``robot/gripper_width``);
* :func:`log_camera` — the head camera's pose and pinhole model, so its images are
  placed in the 3D view and the 3D view can be seen through it;
* :func:`log_shelf` — the shelf's boards and the holding tray, once per recording;
* :func:`log_grasp_labels` — the ground-truth label of every grasp (empty, single,
  double: also a double grasp the robot did not sense) as events under
  ``world/truth/grasps``;

(The layouts a recording of each world opens with are in :mod:`bt_clutter.sim.blueprints`.)

Everything here is for people looking at a run: nothing decides from it.
"""

from __future__ import annotations

import functools
import weakref
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.domain.duplo import COLORS

ARM_COLOR = (200, 200, 210, 255)
FINGER_COLOR = (90, 90, 100, 255)
_meshes_logged: weakref.WeakKeyDictionary[Any, set[int]] = weakref.WeakKeyDictionary()
_environment_logged: weakref.WeakSet[Any] = weakref.WeakSet()
_arm_logged: weakref.WeakKeyDictionary[Any, np.ndarray] = weakref.WeakKeyDictionary()
# Joint (rad) and finger (m) changes below this are "not moved": nothing is logged.
ARM_STILL = 1e-4


@functools.lru_cache(maxsize=32)
def read_obj(file: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a Wavefront OBJ mesh (polygons fanned into triangles).

    Written here rather than handed to rerun's ``Asset3D``: pybullet_data's Panda
    meshes name material files that do not exist, and rerun's loader then drops them.
    """
    vertices: list[list[float]] = []
    triangles: list[list[int]] = []
    with open(file, encoding="utf-8", errors="replace") as handle:
        for line in handle:
            if line.startswith("v "):
                vertices.append([float(v) for v in line.split()[1:4]])
            elif line.startswith("f "):
                corners = [int(part.split("/")[0]) for part in line.split()[1:]]
                corners = [c - 1 if c > 0 else len(vertices) + c for c in corners]
                triangles.extend([corners[0], corners[i], corners[i + 1]]
                                 for i in range(1, len(corners) - 1))
    return np.array(vertices, dtype=np.float32), np.array(triangles, dtype=np.uint32)


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals, so the viewer shades the mesh smoothly."""
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    face = np.cross(b - a, c - a)
    normals = np.zeros_like(vertices)
    for i in range(3):
        np.add.at(normals, triangles[:, i], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(length > 0, length, 1.0)


def _link_pose(body: int, link: int, client: int) -> tuple[Sequence[float], Sequence[float]]:
    """World pose of a link's centre of mass frame (pybullet's collision frames are
    relative to it)."""
    if link == -1:
        return p.getBasePositionAndOrientation(body, physicsClientId=client)
    state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
    return state[0], state[1]


@functools.lru_cache(maxsize=64)
def _link_name(body: int, link: int, client: int) -> str:
    """The URDF name of a link (``panda_link3``, ``panda_hand``)."""
    if link == -1:
        name = p.getBodyInfo(body, physicsClientId=client)[0]
    else:
        name = p.getJointInfo(body, link, physicsClientId=client)[12]
    return name.decode() if isinstance(name, bytes) else str(name)


def log_arm(recorder: Any, robot: Any) -> None:
    """The arm's links under ``world/arm/<URDF link name>``, its joints and gripper width."""
    if not getattr(recorder, "enabled", False):
        return
    body, client = robot.body, robot.client
    joints = np.append(robot.joint_positions(), robot.gripper_width())
    last = _arm_logged.get(recorder)
    if last is not None and np.allclose(last, joints, atol=ARM_STILL):
        return  # the arm has not moved: its last poses still hold
    _arm_logged[recorder] = joints
    logged = _meshes_logged.setdefault(recorder, set())
    for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
        shapes = p.getCollisionShapeData(body, link, physicsClientId=client)
        if not shapes:
            continue
        entity = f"world/arm/{_link_name(body, link, client)}"
        shape = shapes[0]
        if link not in logged:
            mesh = shape[4].decode() if isinstance(shape[4], bytes) else str(shape[4])
            if shape[2] != p.GEOM_MESH or not Path(mesh).is_file():
                continue
            color = FINGER_COLOR if "finger" in Path(mesh).stem else ARM_COLOR
            vertices, triangles = read_obj(mesh)
            vertices = vertices * np.asarray(shape[3], dtype=np.float32)
            recorder.mesh(f"{entity}/mesh", vertices, triangles, color=color,
                          normals=vertex_normals(vertices, triangles))
            logged.add(link)
        pos, orn = _link_pose(body, link, client)
        world_pos, world_orn = p.multiplyTransforms(pos, orn, shape[5], shape[6])
        recorder.transform(entity, world_pos, world_orn)
    recorder.scalar("robot/joints", joints[:-1])
    recorder.scalar("robot/gripper_width", joints[-1])


def log_environment(recorder: Any, client: int, table: int, bins: dict[str, int]) -> None:
    """The static workcell, once per recording: the table top (solid) and the bins
    (wireframes, coloured like their label when it is a colour)."""
    if not getattr(recorder, "enabled", False) or recorder in _environment_logged:
        return
    _environment_logged.add(recorder)

    def box(body: int) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = (np.array(v) for v in p.getAABB(body, physicsClientId=client))
        return (lo + hi) / 2, (hi - lo) / 2

    center, half = box(table)
    recorder.boxes("world/table", [center], [half], labels=["table"], colors=[(205, 185, 150)],
                   solid=True, static=True)
    centers, halves, labels, colors = [], [], [], []
    for label, body in bins.items():
        c, h = box(body)
        centers.append(c)
        halves.append(h)
        labels.append(f"bin {label}")
        colors.append(tuple(int(255 * v) for v in COLORS[label]) if label in COLORS
                      else (120, 120, 120))
    if centers:
        recorder.boxes("world/bins", centers, halves, labels=labels, colors=colors, static=True)


SHELF_BOARD_COLOR = (200, 170, 130)
SUPPORT_COLOR = (160, 135, 105)
TRAY_COLOR = (90, 90, 100)


def log_shelf(recorder: Any, boxes: Sequence[tuple[Sequence[float], Sequence[float]]]) -> None:
    """The shelf's static boxes ``(half_extents, centre)`` — the cabinet whose top is the
    support, the back wall, the sides, the top board, then the tray — once per recording:
    the support solid, the other boards and the tray as wireframes (they would hide the
    inside)."""
    if not getattr(recorder, "enabled", False) or recorder in _environment_logged:
        return
    _environment_logged.add(recorder)
    halves = np.array([b[0] for b in boxes], dtype=float)
    centers = np.array([b[1] for b in boxes], dtype=float)
    # The cabinet as its top 2 cm only: the support board the objects stand on (the
    # full cabinet, floor to support, would hide the arm and the view from below).
    top = centers[0, 2] + halves[0, 2]
    centers[0, 2], halves[0, 2] = top - 0.01, 0.01
    recorder.boxes("world/shelf/support", centers[:1], halves[:1], labels=["support"],
                   colors=[SUPPORT_COLOR], solid=True, static=True)
    recorder.boxes("world/shelf/boards", centers[1:-1], halves[1:-1],
                   labels=["back wall", "side", "side", "top board"][:len(boxes) - 2],
                   colors=[SHELF_BOARD_COLOR] * (len(boxes) - 2), static=True)
    recorder.boxes("world/tray", centers[-1:], halves[-1:], labels=["holding tray"],
                   colors=[TRAY_COLOR], static=True)


def log_camera(recorder: Any, frame: CameraFrame, path: str = "world/camera") -> None:
    """The camera's pose (from the view matrix) and its pinhole (from the projection)."""
    if not getattr(recorder, "enabled", False):
        return
    camera_to_world = np.linalg.inv(np.asarray(frame.view, dtype=float))
    quaternion = Rotation.from_matrix(camera_to_world[:3, :3]).as_quat()  # x, y, z, w
    recorder.transform(path, camera_to_world[:3, 3], quaternion)
    focal = float(frame.projection[1, 1]) * frame.height / 2.0  # fy = cot(fov/2) * H/2
    recorder.pinhole(path, focal, frame.width, frame.height, opengl=True,
                     image_plane_distance=0.25)


def log_grasp_labels(recorder: Any, grasp_log: Sequence[dict[str, Any]], start: int) -> int:
    """Log the grasp labels from index ``start`` on; returns the new start."""
    if not getattr(recorder, "enabled", False):
        return start
    for grasp in grasp_log[start:]:
        kind, held = grasp["kind"], list(grasp["bricks"])
        what = (f": brick {held[0]}" if len(held) == 1 else
                f": bricks {', '.join(str(b) for b in held)}" if held else ": nothing held")
        level = "INFO" if kind == "single" else "WARN"
        recorder.text("world/truth/grasps",
                      f"{'':6s} [truth] {kind} grasp at {grasp['time']:.2f} s{what}", level=level)
    return len(grasp_log)
