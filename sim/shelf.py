"""The pybullet shelf world of interactive object search (thesis 3.4, Fig. 3.8).

A :class:`ShelfWorld` owns one pybullet client (what it shares with the tabletop
world: :class:`~bt_clutter.sim.pybullet_world.PybulletWorld`) holding, in this creation
order: the floor, the shelf (a cabinet whose top is the support board, a back
wall, two sides and a top board that denies a view from above:
:data:`bt_clutter.domain.shelf.SHELF`), the holding tray beside it
(:data:`~bt_clutter.domain.shelf.TRAY`), the Franka Panda in front of the
shelf and the scene's objects (:mod:`bt_clutter.sim.shelf_scenes`). A fixed
RGB-D camera (:data:`SHELF_CAMERA`) above the robot base looks into the
shelf from the front, 19 cm above the support, like the PR2's head Kinect::

    world = ShelfWorld(generate_shelf_scene(n_objects=4, target_depth=1, seed=0))
    frame = world.observe()        # CameraFrame -> perception
    world.robot                    # PandaRobot: primitives drive it
    world.metrics()                # ground truth, for the run summary only
    world.close()

Physics runs at a fixed step; every step advances ``world.clock``. The same
scene and creation order give a bit-identical run on one machine.

Ground truth stays in here, for metrics and tests only: whether the target
is in view (``target_visible_pixels`` counts its pixels in the segmentation
mask), objects dropped off the support or lost (flung out of the workspace:
parked, frozen, far away, DESIGN.md section 7), objects knocked over (tilted
more than :data:`KNOCKED_OVER_TILT`), and every new contact between the
robot and the shelf or the tray (``shelf_collisions``; a touch, not a pass within
Bullet's contact margin: :func:`_touches`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pybullet as p

from bt_clutter.contracts import HasArm, HasFrontReach, HasTray
from bt_clutter.domain.shelf import (
    PITCHED_HAND,
    SHELF,
    SHELF_COLORS,
    TRAY,
    ShelfLayout,
    TrayLayout,
)
from bt_clutter.geometry.shelf import FrontReach
from bt_clutter.params import Param
from bt_clutter.registry import register_world
from bt_clutter.sim import shelf_reach
from bt_clutter.sim.camera import Camera
from bt_clutter.sim.depth_noise import MODELS
from bt_clutter.sim.panda import PandaRobot
from bt_clutter.sim.pybullet_world import PHYSICS_DT, PybulletWorld
from bt_clutter.sim.shelf_scenes import ShelfObjectSpec, ShelfScene, generate_shelf_scene

# 15 solver iterations hold a 250 g object in the fingers as 30 do, at two thirds of the cost
# of a physics step (measured: 0.65 vs 0.98 ms with 6 objects on the shelf).
SOLVER_ITERATIONS = 15
OBJECT_FRICTION = 0.8
SHELF_FRICTION = 0.5
FINGER_FRICTION = 1.5  # rubber-like pads: a light grip holds a 250 g object
SHELF_COLOR = (0.78, 0.66, 0.50, 1.0)
CABINET_COLOR = (0.62, 0.52, 0.40, 1.0)
TRAY_COLOR = (0.35, 0.35, 0.38, 1.0)
TRAY_THICKNESS = 0.02

# The head camera: above the robot base, 19 cm above the support board, looking into the
# shelf and slightly down so the support shows. A 62 deg vertical field of view at 4:3
# spans the whole interior from its front corners to the back wall.
SHELF_CAMERA: dict[str, Any] = {
    "eye": (0.0, 0.0, SHELF.support_z + 0.19),
    "target": (SHELF.front_x + 0.22, 0.0, SHELF.support_z + 0.03),
    "up": (0.0, 0.0, 1.0),
    "width": 320,
    "height": 240,
    "fov_deg": 62.0,
    "near": 0.1,
    "far": 3.0,
}

# Home: the arm folded down and turned towards +Y (away from the tray), below and beside the camera's view.
SHELF_HOME_Q = np.array([1.3, -0.6, 0.0, -2.7, 0.0, 2.2, math.pi / 4 + 1.3])

# Tucked: upper arm tilted back, elbow folded, hand level near the shoulder. Turning the
# base in this posture keeps every link within 0.30 m of the base axis, clear of the
# shelf's front (0.42 m) and the tray; folding into it from a front pose in front of the
# shelf keeps the hand in front of the shelf (measured on the kinematic model).
SHELF_TUCK_Q = np.array([0.0, -1.3, 0.0, -2.7, 0.0, 3.0, math.pi / 4])

# The pitched front hand (approach "front_pitched") points this far down (rad) to grasp,
# and turned edge-on to push: its wrist then rides above the gripper axis and the forearm
# clears the support's front edge reaching into the second row (level, the wrist hangs
# 8.8 cm below the axis and the forearm meets the edge beyond x ~0.58 m). The planner's
# footprints (PITCHED_HAND) assume these.
FRONT_PITCH = math.radians(PITCHED_HAND.grasp_pitch_deg)
EDGE_PITCH = math.radians(PITCHED_HAND.push_pitch_deg)

# An object tilted more than this from upright has been knocked over.
KNOCKED_OVER_TILT = math.radians(30.0)
# A target with at least this many pixels in the camera image is in view (ground truth).
VISIBLE_PIXELS = 30
# Objects beyond this box have escaped the workspace: lost.
WORKSPACE_MIN = (-0.3, -1.0, -0.05)
WORKSPACE_MAX = (1.3, 1.0, 1.6)


def shelf_boxes(layout: ShelfLayout = SHELF, tray: TrayLayout = TRAY
                ) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """The shelf's static boxes ``(half_extents, centre)``: the cabinet below the support
    board (its top face is the support), the back wall, the two sides, the top board, and
    last the holding tray. A priori knowledge: the world builds them, and the robot keeps
    its planned postures clear of them."""
    s, b = layout, layout.board
    cx = (s.front_x + s.back_x + b) / 2.0
    hx = (s.back_x + b - s.front_x) / 2.0
    outer_hy = s.half_width + b
    wall_z = s.support_z + s.clear_height / 2.0
    return [
        ((hx, outer_hy, s.support_z / 2.0), (cx, s.center_y, s.support_z / 2.0)),
        ((b / 2.0, outer_hy, s.clear_height / 2.0), (s.back_x + b / 2.0, s.center_y, wall_z)),
        ((hx, b / 2.0, s.clear_height / 2.0), (cx, s.center_y - s.half_width - b / 2.0, wall_z)),
        ((hx, b / 2.0, s.clear_height / 2.0), (cx, s.center_y + s.half_width + b / 2.0, wall_z)),
        ((hx, outer_hy, b / 2.0), (cx, s.center_y, s.top_z + b / 2.0)),
        ((tray.half_x, tray.half_y, tray.top_z / 2.0),
         (tray.center_x, tray.center_y, tray.top_z / 2.0)),
    ]


@dataclass
class ObjectBody:
    """One object in the simulation: its spec and pybullet body id."""

    index: int
    body: int
    spec: ShelfObjectSpec


def _touches(contact: Sequence[Any]) -> bool:
    """Whether a pybullet contact point is a touch: the bodies meet (distance <= 0) or the
    solver pushed them apart (normal force > 0). Bullet also reports points up to about
    4 mm apart (a mesh link's collision margin) that exchange no force; a link passing
    that close, as the planner's :data:`~bt_clutter.sim.panda_kinematics.OBSTACLE_MARGIN` allows,
    is not a contact."""
    return float(contact[8]) <= 0.0 or float(contact[9]) > 0.0


def _upright_tilt(orn: Sequence[float]) -> float:
    """Angle between the object's up axis and the world's vertical."""
    m = np.array(p.getMatrixFromQuaternion(list(orn))).reshape(3, 3)
    return float(math.acos(float(np.clip(m[2, 2], -1.0, 1.0))))


class ShelfWorld(PybulletWorld):
    """Searching a shelf for a target with a Panda (see the module docstring).

    ``scene``: a :class:`ShelfScene` (or a list of object specs, one of them the
    target). ``settle_time``: simulated seconds the objects settle before the
    clock starts at 0. ``camera``: keyword arguments overriding :data:`SHELF_CAMERA`.
    """

    slot_metrics: ClassVar[Mapping[str, str]] = {
        "relocate": "relocations", "push": "pushes", "remove": "removals",
        "replace": "replacements"}
    # The robot's class (a subclass may add sensing, e.g. the contextual shelf's camera
    # for a cloud categorizer: bt_clutter.sim.shelf_categories).
    robot_class: ClassVar[type[PandaRobot]] = PandaRobot

    def __init__(self, scene: ShelfScene | Sequence[ShelfObjectSpec], *, seed: int = 0,
                 gui: bool = False, settle_time: float = 0.3,
                 camera: dict[str, Any] | None = None, depth_noise: str = "none") -> None:
        self._use_depth_noise(depth_noise, int(seed))
        if not isinstance(scene, ShelfScene):
            scene = ShelfScene(list(scene), name="objects")
        self.scene = scene
        # The scene's name in the run summary (a file's name, or the generator's).
        self.scene_name: str = scene.name or Path(scene.source or "objects").stem
        self.layout: ShelfLayout = scene.layout
        self.tray: TrayLayout = TRAY
        self.seed = int(seed)
        self._open(gui, lambda: self._build(settle_time, camera))

    # ------------------------------------------------------------------ construction

    def _build(self, settle_time: float, camera: dict[str, Any] | None) -> None:
        cid = self.client
        self._start_physics(SOLVER_ITERATIONS)
        self._build_static()
        self.robot = self.robot_class(
            cid, base_position=(0.0, 0.0, 0.0), step=self._physics_step, physics_dt=PHYSICS_DT,
            listener=self, home_q=SHELF_HOME_Q, tuck_q=SHELF_TUCK_Q, front_pitch=FRONT_PITCH,
            edge_pitch=EDGE_PITCH, obstacles=shelf_boxes(self.layout, self.tray))
        for link in (9, 10):
            p.changeDynamics(self.robot.body, link, lateralFriction=FINGER_FRICTION,
                             physicsClientId=cid)
        self._objects = [self._spawn(i, o) for i, o in enumerate(self.scene.objects)]
        self._lost = [False] * len(self._objects)
        cam = dict(SHELF_CAMERA)
        cam.update(camera or {})
        self.camera = Camera(cid, **cam)
        self._last_frame = None
        self._touching = False
        self._counts = {"shelf_collisions": 0, "collision_ticks": 0}
        self._settle(settle_time)  # the episode starts after settling
        self._start = [self._pose(ob) for ob in self._objects]

    def _build_static(self) -> None:
        self.floor = self._floor(0.0)
        boxes = shelf_boxes(self.layout, self.tray)
        colors = [CABINET_COLOR] + [SHELF_COLOR] * (len(boxes) - 2) + [TRAY_COLOR]
        self.static_bodies: list[int] = [self._box(h, c, rgba, SHELF_FRICTION)
                                         for (h, c), rgba in zip(boxes, colors, strict=True)]
        self.shelf_bodies, self.tray_body = self.static_bodies[:-1], self.static_bodies[-1]

    def _spawn(self, index: int, o: ShelfObjectSpec) -> ObjectBody:
        cid = self.client
        rgba = [*SHELF_COLORS[o.color], 1.0]
        if o.shape == "cylinder":
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=o.size[0] / 2.0, height=o.height,
                                         physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=o.size[0] / 2.0, length=o.height,
                                      rgbaColor=rgba, specularColor=[0.1, 0.1, 0.1],
                                      physicsClientId=cid)
        else:
            half = [o.size[0] / 2.0, o.size[1] / 2.0, o.height / 2.0]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba,
                                      specularColor=[0.1, 0.1, 0.1], physicsClientId=cid)
        body = p.createMultiBody(
            baseMass=o.mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
            basePosition=[o.x, o.y, self.layout.support_z + o.height / 2.0],
            baseOrientation=p.getQuaternionFromEuler([0.0, 0.0, o.yaw]),
            physicsClientId=cid)
        # Resting objects sleep until something touches them: fewer contacts to solve.
        p.changeDynamics(body, -1, lateralFriction=OBJECT_FRICTION, spinningFriction=0.002,
                         rollingFriction=0.0005, restitution=0.0, linearDamping=0.04,
                         angularDamping=0.04, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,
                         physicsClientId=cid)
        return ObjectBody(index, body, o)

    # ------------------------------------------------------------------ stepping

    # GraspListener (called by the robot)
    def control_tick(self) -> None:
        self._police()
        touching = any(
            _touches(c) for body in (*self.shelf_bodies, self.tray_body)
            for c in p.getContactPoints(self.robot.body, body, physicsClientId=self.client))
        if touching:
            self._counts["collision_ticks"] += 1
            if not self._touching:
                self._counts["shelf_collisions"] += 1
        self._touching = touching

    def gripper_closed(self, grasp: bool) -> None:
        pass

    def gripper_opened(self) -> None:
        pass

    def front_reach(self) -> FrontReach:
        """Where the robot's front hand reaches into this shelf: its own reach model
        (:mod:`bt_clutter.sim.shelf_reach`; IK among the shelf's boards, known a priori,
        no object consulted)."""
        return shelf_reach.front_reach(self.robot, self.layout, self.tray)

    # ------------------------------------------------------------------ ground truth (private)

    def _pose(self, ob: ObjectBody) -> tuple[np.ndarray, np.ndarray]:
        pos, orn = p.getBasePositionAndOrientation(ob.body, physicsClientId=self.client)
        return np.array(pos), np.array(orn)

    def _park(self, ob: ObjectBody) -> None:
        spot = (WORKSPACE_MIN[0] - 0.5 - 0.2 * ob.index, WORKSPACE_MIN[1] - 0.5,
                ob.spec.height / 2.0)
        self._park_body(ob.body, spot)

    def _lost_at_start(self) -> list[str]:
        out = []
        for ob in self._objects:
            where = self._where(ob)
            if where in ("lost", "dropped"):
                pos, _ = self._pose(ob)
                out.append(f"object {ob.index} ({ob.spec.kind}) {where} at x={pos[0]:.3f}, "
                           f"y={pos[1]:.3f}, z={pos[2]:.3f}")
        return out

    def _police(self) -> None:
        lo, hi = np.array(WORKSPACE_MIN), np.array(WORKSPACE_MAX)
        for ob in self._objects:
            if self._lost[ob.index]:
                continue
            pos, orn = self._pose(ob)
            if (not np.all(np.isfinite(pos)) or not np.all(np.isfinite(orn))
                    or np.any(pos < lo) or np.any(pos > hi)):
                self._lost[ob.index] = True
                self._park(ob)

    def _where(self, ob: ObjectBody) -> str:
        """``lost``, ``shelf``, ``tray``, ``held`` (above the floor, off both) or ``dropped``."""
        if self._lost[ob.index]:
            return "lost"
        pos, _ = self._pose(ob)
        s, t = self.layout, self.tray
        bottom = pos[2] - ob.spec.height / 2.0
        if (s.front_x - 0.02 <= pos[0] <= s.back_x and abs(pos[1] - s.center_y) <= s.half_width
                and abs(bottom - s.support_z) < 0.05):
            return "shelf"
        if (abs(pos[0] - t.center_x) <= t.half_x + 0.02 and abs(pos[1] - t.center_y) <= t.half_y + 0.02
                and abs(bottom - t.top_z) < 0.05):
            return "tray"
        if bottom > min(s.support_z, t.top_z) - 0.05:
            return "held"
        return "dropped"

    # ------------------------------------------------------------------ World protocol

    def target_visible_pixels(self) -> int:
        """Pixels of the target in the camera image now (ground truth, metrics only)."""
        seg = self.camera.segmentation()
        target = self._objects[self.scene.target_index].body
        return int(np.count_nonzero((seg & ((1 << 24) - 1)) == target))

    def metrics(self) -> dict[str, Any]:
        """Ground-truth figures of the episode so far."""
        where = [self._where(ob) for ob in self._objects]
        tilted = sum(1 for ob, w in zip(self._objects, where, strict=True)
                     if w != "lost" and _upright_tilt(self._pose(ob)[1].tolist()) > KNOCKED_OVER_TILT)
        pixels = self.target_visible_pixels()
        return {
            "objects": len(self._objects),
            "target_found": pixels >= VISIBLE_PIXELS,
            "target_pixels": pixels,
            "dropped_objects": where.count("dropped"),
            "lost_objects": where.count("lost"),
            "knocked_over": tilted,
            "on_tray": where.count("tray"),
            "target_on_tray": where[self.scene.target_index] == "tray",
            "shelf_collisions": self._counts["shelf_collisions"],
            "shelf_contact_ticks": self._counts["collision_ticks"],
            "moved_objects": sum(
                1 for ob, start in zip(self._objects, self._start, strict=True)
                if np.linalg.norm(self._pose(ob)[0][:2] - start[0][:2]) > 0.02),
        }

    def blueprint(self) -> Any:
        from bt_clutter.sim.blueprints import shelf_blueprint

        return shelf_blueprint()

    def log_tick(self, recorder: Any) -> None:
        """The arm's links, every tick when recording (nothing when it has not moved)."""
        from bt_clutter.sim.viewer import log_arm

        log_arm(recorder, self.robot)

    def log_to(self, recorder: Any) -> None:
        """The shelf and tray (once), the camera's pose and pinhole, the last observation's
        images, the true object boxes and the arm."""
        from bt_clutter.sim.viewer import log_camera, log_shelf

        frame = self._last_frame or self.observe()
        log_shelf(recorder, shelf_boxes(self.layout, self.tray))
        log_camera(recorder, frame)
        self._log_images(recorder)
        centers, halves, labels, colors = [], [], [], []
        for ob in self._objects:
            if self._lost[ob.index]:
                continue
            lo, hi = p.getAABB(ob.body, physicsClientId=self.client)
            centers.append((np.array(lo) + np.array(hi)) / 2)
            halves.append((np.array(hi) - np.array(lo)) / 2)
            labels.append(f"{ob.spec.kind} ({ob.spec.color})" + (" TARGET" if ob.spec.target else ""))
            colors.append([int(255 * c) for c in SHELF_COLORS[ob.spec.color]])
        if centers:
            recorder.boxes("world/truth/objects", np.array(centers), np.array(halves),
                           labels=labels, colors=np.array(colors, dtype=np.uint8))
        else:
            recorder.clear("world/truth/objects")
        self.log_tick(recorder)

    # ------------------------------------------------------------------ for tests and oracles only

    def truth_objects(self) -> list[ShelfObjectSpec]:
        """Current true poses as specs (lost objects keep their last spec). Tests only."""
        out = []
        for ob in self._objects:
            pos, orn = self._pose(ob)
            m = np.array(p.getMatrixFromQuaternion(orn.tolist())).reshape(3, 3)
            out.append(replace(ob.spec, x=float(pos[0]), y=float(pos[1]),
                               yaw=math.atan2(m[1, 0], m[0, 0])))
        return out

    def truth_body_ids(self) -> list[int]:
        """pybullet body ids of the objects, in scene order (to read segmentation masks)."""
        return [ob.body for ob in self._objects]

    def truth_where(self) -> list[str]:
        return [self._where(ob) for ob in self._objects]

    def truth_contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which world points lie inside (or within ``margin`` of) an object. Tests only."""
        inside = np.zeros(len(points), dtype=bool)
        for ob in self._objects:
            if self._lost[ob.index]:
                continue
            pos, orn = self._pose(ob)
            rot = np.array(p.getMatrixFromQuaternion(orn.tolist())).reshape(3, 3)
            local = (points - pos) @ rot
            o = ob.spec
            in_z = np.abs(local[:, 2]) <= o.height / 2.0 + margin
            if o.shape == "cylinder":
                in_xy = np.hypot(local[:, 0], local[:, 1]) <= o.size[0] / 2.0 + margin
            else:
                in_xy = ((np.abs(local[:, 0]) <= o.size[0] / 2.0 + margin)
                         & (np.abs(local[:, 1]) <= o.size[1] / 2.0 + margin))
            inside |= in_z & in_xy
        return inside

    def teleport_object(self, index: int, x: float, y: float, yaw: float = 0.0) -> None:
        """Stand object ``index`` upright at ``(x, y)`` on the support, at rest. Tests only."""
        ob = self._objects[index]
        z = self.layout.support_z + ob.spec.height / 2.0
        self._teleport_body(ob.body, [x, y, z], yaw)


def resolve_shelf_scene(scene: Any, seed: int = 0, objects: int = 4, target_depth: int = 1,
                        hidden: int | None = None) -> ShelfScene:
    """A :class:`ShelfScene` from a scene file path, a ShelfScene, a list of specs, or
    ``None`` (generated: ``objects`` besides the target, the target at ``target_depth``,
    seeded by ``seed``)."""
    if scene is None:
        return generate_shelf_scene(n_objects=objects, target_depth=target_depth, hidden=hidden,
                                    seed=seed)
    if isinstance(scene, ShelfScene):
        return scene
    if isinstance(scene, str | Path):
        from bt_clutter.sim.shelf_scene_file import load_shelf_scene

        return load_shelf_scene(scene)
    if isinstance(scene, Sequence) and all(isinstance(o, ShelfObjectSpec) for o in scene):
        return ShelfScene(list(scene), name="objects")
    raise TypeError(f"a shelf scene is None, a scene file path, a ShelfScene or a list of "
                    f"ShelfObjectSpec, not {scene!r}")


@register_world(
    "shelf",
    params={
        "objects": Param(int, 4, "generated scenes: objects besides the target"),
        "target_depth": Param(int, 1, "generated scenes: objects in front of the target"),
        "hidden": Param(int, -1, "generated scenes: objects behind another (-1: random)"),
        "settle_time": Param(float, 0.3, "simulated seconds the objects settle before the "
                             "clock starts"),
        # Issue 13, contextual object search on the shelf (bt_clutter.sim.shelf_categories).
        "context": Param(str, "", "a context file (or shipped name): objects get categories "
                         "sampled from its MRF over columns x rows cells (empty: plain scenes)"),
        "columns": Param(int, 4, "with a context: front-view columns of the MRF grid",
                         minimum=1),
        "rows": Param(int, 2, "with a context: depth rows of the MRF grid (the Panda puts "
                      "objects into the first reach_rows; deeper rows are searched by "
                      "looking)", minimum=1, maximum=3),
        "reach_rows": Param(int, 2, "with a context: depth rows the Panda puts objects into, "
                            "front first (the pitched hand reaches the second row)",
                            minimum=1, maximum=2),
        "depth_noise": Param(str, "none", "the camera's depth noise: none (perfect depth) or "
                             "kinect (a structured-light RGB-D camera; "
                             "docs/methods/depth-noise.md)", choices=tuple(MODELS)),
    },
    doc="Thesis 3.4 shelf: objects on a shelf seen from the front, a Panda, a holding tray.",
    # A tree written for another world (trees/contextual_search.yaml) rebound with
    # `--world shelf` gets the contextual shelf: categorized objects and these slots.
    slots={"categorize": "shelf_contextual.categorize", "relocate": "shelf_contextual.relocate",
           "remove": "shelf_contextual.remove", "replace": "shelf_contextual.replace",
           "push": "shelf_contextual.push"},
    rebind_params={"context": "default", "objects": 5},
    provides=(HasArm, HasTray, HasFrontReach),
)
def make_shelf(scene: Any, seed: int, gui: bool = False, objects: int = 4, target_depth: int = 1,
               hidden: int = -1, settle_time: float = 0.3, context: str = "", columns: int = 4,
               rows: int = 2, reach_rows: int = 2, depth_noise: str = "none") -> ShelfWorld:
    """Pybullet shelf with objects, the target hidden among them, a Panda and a front camera.

    With a ``context``: the contextual shelf of issue 13, ``objects`` + 1 categorized
    objects (the target one of them) sampled from the context's MRF."""
    if context:
        from bt_clutter.sim.shelf_categories import make_contextual_shelf

        return make_contextual_shelf(scene, seed, gui, context=context, columns=columns,
                                     rows=rows, objects=objects + 1, depth=target_depth,
                                     reach_rows=reach_rows, settle_time=settle_time, depth_noise=depth_noise)
    resolved = resolve_shelf_scene(scene, seed, objects, target_depth,
                                   None if hidden < 0 else hidden)
    return ShelfWorld(resolved, seed=seed, gui=gui, settle_time=settle_time,
                      depth_noise=depth_noise)


def _check_shelf_params(params: Mapping[str, Any]) -> list[str]:
    """With a context (issue 13) the objects and the target must fit the MRF's cells."""
    if not params.get("context"):
        return []
    cells = int(params.get("columns", 4)) * int(params.get("rows", 2))
    n = int(params.get("objects", 4)) + 1
    if n > cells:
        return [f"objects={params.get('objects')} and the target ({n}) do not fit in "
                f"columns x rows = {cells} cells"]
    if int(params.get("target_depth", 1)) >= int(params.get("rows", 2)):
        return [f"target_depth={params.get('target_depth')} needs more than "
                f"rows={params.get('rows')} depth rows"]
    return []


make_shelf.check_params = _check_shelf_params
