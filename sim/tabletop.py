"""The pybullet tabletop world of thesis chapter 2: Duplo bricks, bins, a Panda, a head camera.

A :class:`TabletopWorld` owns one pybullet client (``p.DIRECT``, or ``p.GUI``
when asked and a display exists; :class:`~bt_clutter.sim.pybullet_world.PybulletWorld`
holds what it shares with the shelf world) holding, in this creation order: the floor,
the table (:mod:`sim.layout`), the bin stand and one open bin per label
(:mod:`sim.bins`), the Franka Panda at the table's near edge
(:class:`sim.panda.PandaRobot`) and the bricks of the scene (:mod:`sim.bricks`).
The head camera (:class:`sim.camera.Camera`, a Kinect looking down at the
table from the robot's side) gives the observations::

    world = TabletopWorld([BrickSpec("2x2", "red", 0.5, 0.0, 0.0096)], sort_by="color")
    frame = world.observe()              # CameraFrame -> perception
    robot = world.robot                  # PandaRobot: primitives drive it
    robot.bins["red"]                    # drop position above the red bin (a priori)
    ...
    world.metrics()                      # ground truth, for the run summary only
    world.close()

Physics runs at a fixed :data:`PHYSICS_DT`; every physics step advances
``world.clock`` (a :class:`~bt_clutter.clock.SimClock`), and the robot's
motions step it, one control tick (:data:`sim.panda.CONTROL_DT`) per
generator step. The same bricks, seed and creation order give a bit-identical
run on one machine.

Robustness: once per control tick the world checks every brick. A brick that
left the workspace box (:data:`sim.layout.WORKSPACE_MIN`/``MAX``: flung off,
fallen to the floor) or whose state became non-finite is counted lost for
good and parked, frozen, outside the scene, so the episode goes on.
Faster physics, off by default and on in the efficient tree's world
(``trees/sort.yaml``; each changes the chaotic course of an episode, so
figures measured without it do not carry over): with
``freeze_sorted`` a brick that came to rest inside a bin is made static
(nothing touches a sorted brick again but bricks dropped on it); with
``sleep_resting`` bricks that all rested for :data:`REST_TICKS` ticks away
from the hand are put to sleep then, instead of after Bullet's 2 s;
``ik_path_step``/``ik_iterations`` sample the arm's straight motions more
coarsely (:class:`sim.panda.PandaRobot`).

Ground truth (which brick is where, which bodies the gripper holds) stays in
here: primitives only see the camera and what the robot senses (gripper
width, its own pose). The world labels every gripper close from ground truth
once the hand has lifted (empty / single / double grasp), for the metrics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
import pybullet as p

from bt_clutter.contracts import HasArm
from bt_clutter.domain.duplo import BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.domain.tabletop import (
    REACH_RADIUS,
    ROBOT_BASE_XYZ,
    TABLE_CENTER_XY,
    TABLE_HALF_EXTENTS,
    TABLE_TOP_Z,
)
from bt_clutter.params import Param
from bt_clutter.registry import register_world
from bt_clutter.sim.bins import Bin, create_bins
from bt_clutter.sim.bricks import BrickBody, spawn_bricks, yaw_of
from bt_clutter.sim.camera import HEAD_CAMERA, Camera
from bt_clutter.sim.depth_noise import MODELS
from bt_clutter.sim.find_metrics import find_metrics
from bt_clutter.sim.layout import FLOOR_Z, WORKSPACE_MAX, WORKSPACE_MIN
from bt_clutter.sim.panda import PandaRobot
from bt_clutter.sim.panda_kinematics import EE_LINK, IK_ITERATIONS, PATH_STEP
from bt_clutter.sim.pybullet_world import PHYSICS_DT, PybulletWorld
from bt_clutter.sim.scene_file import resolve_scene
from bt_clutter.sim.scene_geometry import occupancy_density, separate_touching

SOLVER_ITERATIONS = 30
TABLE_THICKNESS = 0.04
TABLE_FRICTION = 0.4
TABLE_COLOR = (0.80, 0.72, 0.58, 1.0)
SORT_BY = ("color", "size")
# A brick is "held" when it rose at least this much with the hand after a close.
HELD_RISE = 0.015
# The hand must rise this much above where it closed before a grasp is labelled.
LIFT_TO_LABEL = 0.03
# Bricks moving faster than this off the table are "in transit" (falling, carried).
RESTING_SPEED = 0.05
# The GUI's view (distance m, yaw deg, pitch deg, target) when run with --gui.
GUI_CAMERA = (1.1, 60, -40, [0.45, -0.1, 0.0])
BIN_FRICTION = 0.5
# The table's legs and the pedestal the Panda stands on.
TABLE_LEG_HALF = 0.02  # legs are 4 cm square
TABLE_LEG_INSET = 0.04  # from the table's corners
PEDESTAL_HALF = 0.09
PEDESTAL_OFFSET_X = -0.02  # behind the robot base
PEDESTAL_COLOR = (0.25, 0.25, 0.28, 1.0)
# Ground truth of a grasp: a brick is between the fingers when its centre lies within
# this box of the grasp target's frame (x along the fingers' faces, y across the gap
# beyond the open fingers, z along the approach).
HELD_BOX_X = 0.04
HELD_BOX_Y_MARGIN = 0.02
HELD_BOX_Z = (-0.035, 0.03)
# Where lost bricks are parked (beyond the workspace, a row along -X) and the heights
# counted as "on the table" (a brick this far below the top has fallen; this far
# above is in the air).
PARK_OFFSET = 0.5
PARK_PITCH = 0.08
ON_TABLE_Z = (-0.01, 0.12)
# Bullet lets a body sleep after 2 s below its sleeping thresholds, and wakes a whole
# island (a pile of touching bricks) when anything touches one of them. Waiting out
# those 2 s after every grasp kept ~30 resting bricks in the solver for most of an
# episode at 36 bricks (about 60% of the physics time). With ``sleep_resting``, once
# every awake brick away from the hand moved less than these speeds over the last few
# control ticks, they are put to sleep at once; Bullet wakes them on contact as before.
# Off by default, like the other options below: each one changes which bricks the
# thesis' tree loses at 857 bricks/m², by chaos rather than by any rule we found
# (README, Benchmarks). One brick lost with it, stepped through: it lay on the third
# level of a pile, creeping at 2-4 mm/s and 0.03 rad/s (below these speeds; stacked
# boxes creep so in Bullet, asleep or not), and tipped over the table's near edge
# during a spread 17 cm away.
# Bricks in neighbouring bins overlap through the bins' walls in Bullet's broadphase,
# so every drop into a bin woke the bricks already sorted: with ``freeze_sorted`` a
# brick at rest in a bin (for REST_TICKS, clear of the hand) is made static instead.
REST_LINEAR_SPEED = 0.005  # m/s
REST_ANGULAR_SPEED = 0.05  # rad/s
REST_TICKS = 3  # control ticks (0.1 s each) at rest before a brick is put to sleep
SLEEP_HAND_CLEARANCE = 0.10  # m from the grasp target: bricks nearer stay awake
# Coarser IK for the open table (``ik_path_step``, ``ik_iterations``): samples 2 cm
# apart along straight motions and 30 iterations per IK round instead of 1 cm and 60.
# Replaying one episode's 1,063 IK solves, 30 iterations took 39% less time, solved
# all but one more (43 -> 44 failed, then retried) and reached 0.37 mm on average
# (0.32 mm).
FAST_PATH_STEP = 0.02  # m
FAST_IK_ITERATIONS = 30


def bin_labels(sort_by: str) -> list[str]:
    """The bins the world builds: one per colour or one per size class."""
    if sort_by not in SORT_BY:
        raise ValueError(f"sort_by must be one of {SORT_BY}, not {sort_by!r}")
    return list(COLORS) if sort_by == "color" else list(BRICK_SIZES)


class TabletopWorld(PybulletWorld):
    """Sorting Duplo bricks into bins with a Panda (see the module docstring).

    ``bricks``: the scene, in creation order. ``sort_by``: ``"color"`` or
    ``"size"`` (which bins exist). ``settle_time``: simulated seconds the
    bricks settle before the clock starts at 0. ``camera``: keyword arguments
    for :class:`sim.camera.Camera` (default: ``sim.camera.HEAD_CAMERA``).
    ``depth_noise``: the camera's depth noise (:data:`bt_clutter.sim.depth_noise.MODELS`).
    """

    # Summary metric counting each primitive slot's executions (thesis Table 2.1).
    slot_metrics: ClassVar[Mapping[str, str]] = {
        "pick_drop": "pickup_attempts", "spread": "spreads", "tumble": "tumbles"}
    scene_name: str = "bricks"  # the scene's name in the run summary (make_tabletop sets it)

    def __init__(
        self,
        bricks: Sequence[BrickSpec],
        *,
        seed: int = 0,
        sort_by: str = "color",
        gui: bool = False,
        settle_time: float = 0.25,
        camera: dict[str, Any] | None = None,
        sleep_resting: bool = False,
        freeze_sorted: bool = False,
        ik_path_step: float = PATH_STEP,
        ik_iterations: int = IK_ITERATIONS,
        depth_noise: str = "none",
        find_color: str | None = None,
        find_size: str | None = None,
    ) -> None:
        labels = bin_labels(sort_by)
        # The brick a find task looks for (sim.find_metrics): ground truth for metrics only.
        self.find = (find_color, find_size) if find_color and find_size else None
        self.seed = int(seed)
        self._use_depth_noise(depth_noise, self.seed)
        self.sort_by = sort_by
        self.sleep_resting = bool(sleep_resting)
        self.freeze_sorted = bool(freeze_sorted)
        self._ik_path_step, self._ik_iterations = float(ik_path_step), int(ik_iterations)
        self._open(gui, lambda: self._build(bricks, labels, sort_by, settle_time, camera))

    def _build(self, bricks: Sequence[BrickSpec], labels: list[str], sort_by: str,
               settle_time: float, camera: dict[str, Any] | None) -> None:
        cid = self.client
        if self.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=cid)
            p.resetDebugVisualizerCamera(*GUI_CAMERA, physicsClientId=cid)
        # Pyramid friction (no cone) and 30 solver iterations: ~0.3 ms per step with 18
        # bricks in a pile; fewer iterations let 5 g bricks squeezed by the fingers slip.
        self._start_physics(SOLVER_ITERATIONS, enableConeFriction=0)
        self._build_static()
        self._bins: dict[str, Bin] = create_bins(cid, labels)
        for b in self._bins.values():
            p.changeDynamics(b.body, -1, lateralFriction=BIN_FRICTION, physicsClientId=cid)
        self.bins: dict[str, np.ndarray] = {k: b.drop_position for k, b in self._bins.items()}
        self.robot = PandaRobot(cid, base_position=ROBOT_BASE_XYZ, step=self._physics_step,
                                physics_dt=PHYSICS_DT, listener=self,
                                path_step=self._ik_path_step, ik_iterations=self._ik_iterations)
        self.robot.bins = dict(self.bins)
        self.robot.sort_by = sort_by
        self._bricks: list[BrickBody] = spawn_bricks(cid, separate_touching(bricks))
        self._lost = [False] * len(self._bricks)
        self._frozen = [False] * len(self._bricks)  # static in a bin (freeze_sorted)
        self._rest_ticks = [0] * len(self._bricks)
        cam_args = dict(HEAD_CAMERA)
        cam_args.update(camera or {})
        self.camera = Camera(cid, **cam_args)
        self.camera.cull_outside_view(self.robot.body)
        self._last_frame = None
        # Grasp labelling (ground truth, private).
        self._pending: dict[str, Any] | None = None
        self._counts = {"pickup_attempts": 0, "empty_grasps": 0, "double_grasps": 0,
                        "single_grasps": 0}
        self.grasp_log: list[dict[str, Any]] = []
        self._settle(settle_time)  # the episode starts after settling
        settled = self._settled = self.truth_bricks()
        self._initial_density = occupancy_density(settled) if settled else 0.0

    # ------------------------------------------------------------------ construction

    def _build_static(self) -> None:
        self.floor = self._floor(FLOOR_Z)
        tx, ty = TABLE_CENTER_XY
        hx, hy = TABLE_HALF_EXTENTS
        self.table = self._box((hx, hy, TABLE_THICKNESS / 2),
                               (tx, ty, TABLE_TOP_Z - TABLE_THICKNESS / 2), TABLE_COLOR,
                               TABLE_FRICTION)
        leg_h = TABLE_TOP_Z - TABLE_THICKNESS - FLOOR_Z
        for sx in (-1, 1):
            for sy in (-1, 1):
                self._box((TABLE_LEG_HALF, TABLE_LEG_HALF, leg_h / 2),
                          (tx + sx * (hx - TABLE_LEG_INSET), ty + sy * (hy - TABLE_LEG_INSET),
                           FLOOR_Z + leg_h / 2),
                          TABLE_COLOR)
        bx, by, bz = ROBOT_BASE_XYZ
        ped_h = bz - FLOOR_Z
        self._box((PEDESTAL_HALF, PEDESTAL_HALF, ped_h / 2),
                  (bx + PEDESTAL_OFFSET_X, by, FLOOR_Z + ped_h / 2), PEDESTAL_COLOR)

    # ------------------------------------------------------------------ stepping

    # GraspListener (called by the robot)
    def control_tick(self) -> None:
        self._police()
        if self._pending is not None:
            pos = self._hand()[0]
            if pos[2] - self._pending["hand_z"] >= LIFT_TO_LABEL:
                self._label_grasp()

    def gripper_closed(self, grasp: bool) -> None:
        if self._pending is not None:
            self._label_grasp()
        if not grasp:
            return
        self._counts["pickup_attempts"] += 1
        pos, _ = self._hand()
        self._pending = {
            "hand_z": float(pos[2]),
            "time": self.clock.now,
            "z": [bb.pose(self.client)[0][2] for bb in self._bricks],
        }

    def gripper_opened(self) -> None:
        if self._pending is not None:
            self._label_grasp()

    # ------------------------------------------------------------------ ground truth (private)

    def _hand(self) -> tuple[np.ndarray, np.ndarray]:
        ls = p.getLinkState(self.robot.body, EE_LINK, computeForwardKinematics=True,
                            physicsClientId=self.client)
        return np.array(ls[4]), np.array(ls[5])

    def _held(self, rise_from: Sequence[float] | None = None) -> list[int]:
        """Indices of bricks between the fingers (and, if given, risen since ``rise_from``)."""
        hand_pos, hand_orn = self._hand()
        rot = np.array(p.getMatrixFromQuaternion(hand_orn.tolist())).reshape(3, 3)
        half_gap = self.robot.gripper_width() / 2
        held = []
        for bb in self._bricks:
            if self._lost[bb.index]:
                continue
            pos, _ = bb.pose(self.client)
            local = rot.T @ (pos - hand_pos)
            if not (abs(local[0]) < HELD_BOX_X and abs(local[1]) < half_gap + HELD_BOX_Y_MARGIN
                    and HELD_BOX_Z[0] < local[2] < HELD_BOX_Z[1]):
                continue
            if rise_from is not None and pos[2] - rise_from[bb.index] < HELD_RISE:
                continue
            held.append(bb.index)
        return held

    def _label_grasp(self) -> None:
        pending, self._pending = self._pending, None
        if pending is None:
            return
        held = self._held(pending["z"])
        kind = "empty" if not held else ("single" if len(held) == 1 else "double")
        self._counts[f"{kind}_grasps"] += 1
        self.grasp_log.append({"time": pending["time"], "kind": kind, "bricks": held})

    def _park(self, bb: BrickBody) -> None:
        """Freeze a lost brick far outside the scene."""
        h = bb.dims[2]
        spot = (WORKSPACE_MIN[0] - PARK_OFFSET - PARK_PITCH * bb.index, WORKSPACE_MIN[1] - PARK_OFFSET,
                FLOOR_Z + h / 2)
        self._park_body(bb.body, spot)

    def _lost_at_start(self) -> list[str]:
        out = []
        for bb in self._bricks:
            where = self._where(bb)
            if where in ("lost", "transit"):
                pos, _ = bb.pose(self.client)
                out.append(f"brick {bb.index} ({bb.spec.color} {bb.spec.size}) at x={pos[0]:.3f}, "
                           f"y={pos[1]:.3f}, z={pos[2]:.3f}")
        return out

    def _police(self) -> None:
        """Park bricks that left the workspace, and put resting bricks to sleep.

        One pass per control tick over the bricks, in plain Python: at 36 bricks a
        numpy pass per brick cost more than the tree. A sleeping brick (Bullet zeroes
        its velocity) has not moved since it was last checked, so it is skipped.
        """
        cid = self.client
        lo, hi = WORKSPACE_MIN, WORKSPACE_MAX
        awake: list[tuple[BrickBody, tuple[float, ...]]] = []
        for bb in self._bricks:
            if self._lost[bb.index] or self._frozen[bb.index]:
                continue
            lin, ang = p.getBaseVelocity(bb.body, physicsClientId=cid)
            if not any(lin) and not any(ang):
                self._rest_ticks[bb.index] = 0
                continue
            pos, orn = p.getBasePositionAndOrientation(bb.body, physicsClientId=cid)
            if not all(math.isfinite(v) for v in (*pos, *orn)) or any(
                    v < a or v > b for v, a, b in zip(pos, lo, hi, strict=True)):
                self._lost[bb.index] = True
                self._park(bb)
                continue
            if self.sleep_resting or self.freeze_sorted:
                resting = (math.hypot(*lin) < REST_LINEAR_SPEED
                           and math.hypot(*ang) < REST_ANGULAR_SPEED)
                ticks = self._rest_ticks[bb.index] = self._rest_ticks[bb.index] + 1 if resting else 0
                if ticks >= REST_TICKS and self.freeze_sorted and self._freeze_if_sorted(bb, pos):
                    continue
                if self.sleep_resting:
                    awake.append((bb, pos))
        if awake:
            self._sleep_resting(awake)

    def _freeze_if_sorted(self, bb: BrickBody, pos: Sequence[float]) -> bool:
        """Make a brick resting inside a bin, clear of the hand, static (see REST_TICKS);
        whether it was."""
        if not any(b.contains(pos) for b in self._bins.values()) or p.getContactPoints(
                bodyA=bb.body, bodyB=self.robot.body, physicsClientId=self.client):
            return False
        p.resetBaseVelocity(bb.body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        p.changeDynamics(bb.body, -1, mass=0.0, physicsClientId=self.client)
        self._frozen[bb.index] = True
        return True

    def _sleep_resting(self, awake: Sequence[tuple[BrickBody, tuple[float, ...]]]) -> None:
        """Put the awake bricks to sleep once all of them away from the hand have rested
        for REST_TICKS; bricks near the hand (held, touched, about to be) stay awake.

        Like Bullet's own rule (an island sleeps when all its bodies rest), over the
        whole table at once, without Bullet's 2 s wait."""
        hand = self._hand()[0]
        clear = [bb for bb, pos in awake
                 if math.dist(pos, hand) > SLEEP_HAND_CLEARANCE]
        if not clear or any(self._rest_ticks[bb.index] < REST_TICKS for bb in clear):
            return
        for bb in clear:
            if not p.getContactPoints(bodyA=bb.body, bodyB=self.robot.body,
                                      physicsClientId=self.client):
                p.changeDynamics(bb.body, -1, activationState=p.ACTIVATION_STATE_SLEEP,
                                 physicsClientId=self.client)
                self._rest_ticks[bb.index] = 0

    def _on_table(self, pos: np.ndarray) -> bool:
        tx, ty = TABLE_CENTER_XY
        hx, hy = TABLE_HALF_EXTENTS
        return (abs(pos[0] - tx) <= hx and abs(pos[1] - ty) <= hy
                and TABLE_TOP_Z + ON_TABLE_Z[0] <= pos[2] <= TABLE_TOP_Z + ON_TABLE_Z[1])

    def _where(self, bb: BrickBody) -> str:
        """``lost``, ``bin:<label>``, ``table``, ``transit`` (ground truth)."""
        if self._lost[bb.index]:
            return "lost"
        pos, _ = bb.pose(self.client)
        for label, b in self._bins.items():
            if b.contains(pos):
                return f"bin:{label}"
        lin, _ = p.getBaseVelocity(bb.body, physicsClientId=self.client)
        moving = float(np.linalg.norm(lin)) > RESTING_SPEED
        if self._on_table(pos):
            r = math.hypot(pos[0] - ROBOT_BASE_XYZ[0], pos[1] - ROBOT_BASE_XYZ[1])
            if r > REACH_RADIUS and not moving:
                return "lost"  # too far on the table to be picked
            return "table"
        if moving or self._held():
            return "transit"
        return "lost"  # resting off the table and not in a bin: unreachable

    # ------------------------------------------------------------------ World protocol

    def metrics(self) -> dict[str, Any]:
        """Ground-truth figures of the episode so far (thesis 2.6)."""
        if self._pending is not None:
            self._label_grasp()
        where = [self._where(bb) for bb in self._bricks]
        correct = sum(1 for bb, w in zip(self._bricks, where, strict=True)
                      if w == f"bin:{bb.label(self.sort_by)}")
        in_bins = sum(1 for w in where if w.startswith("bin:"))
        lost = where.count("lost")
        found = {} if self.find is None else find_metrics(
            self._settled, self.truth_bricks(), where, *self.find, sort_by=self.sort_by)
        return {
            **found,
            "objects": len(self._bricks),
            "sorted_correctly": correct,
            "misplaced": in_bins - correct,
            "lost_objects": lost,
            "remaining_on_table": where.count("table"),
            "in_transit": where.count("transit"),
            "pickup_attempts": self._counts["pickup_attempts"],
            "empty_grasps": self._counts["empty_grasps"],
            "double_grasps": self._counts["double_grasps"],
            "occupancy_density": self._initial_density,
            # Thesis Table 2.1: a failure is an empty grasp, a double grasp or a lost object.
            "failures": self._counts["empty_grasps"] + self._counts["double_grasps"] + lost,
            # Robot time per correctly sorted brick (thesis 2.6: 44.7 s on the PR2);
            # null while none is sorted.
            "sim_time_per_sorted_brick": (round(self.clock.now / correct, 3) if correct
                                          else None),
        }

    def _counts_now(self) -> dict[str, int]:
        """Ground-truth counts without side effects (metrics() labels pending grasps)."""
        where = [self._where(bb) for bb in self._bricks]
        correct = sum(1 for bb, w in zip(self._bricks, where, strict=True)
                      if w == f"bin:{bb.label(self.sort_by)}")
        failures = self._counts["empty_grasps"] + self._counts["double_grasps"] + where.count("lost")
        return {"sorted_correctly": correct, "failures": failures,
                "remaining_on_table": where.count("table")}

    def progress(self) -> str:
        """Bricks in their right bin and failures so far (ground truth; display only)."""
        counts = self._counts_now()
        return f"sorted {counts['sorted_correctly']}/{len(self._bricks)}, failures {counts['failures']}"

    def blueprint(self) -> Any:
        from bt_clutter.sim.blueprints import tabletop_blueprint

        return tabletop_blueprint()

    def log_tick(self, recorder: Any) -> None:
        """What moves between observations (the runner calls this every tick when
        recording): the arm, the true bricks and the label of each new grasp."""
        from bt_clutter.sim.viewer import log_arm, log_grasp_labels

        log_arm(recorder, self.robot)
        self._log_truth_bricks(recorder)
        logged = getattr(self, "_grasps_logged", (None, 0))
        start = logged[1] if logged[0] is recorder else 0
        self._grasps_logged = (recorder, log_grasp_labels(recorder, self.grasp_log, start))

    def log_to(self, recorder: Any) -> None:
        """The last observation's camera images (placed in 3D by the camera's pinhole),
        everything :meth:`log_tick` logs, and the ground-truth counts so far."""
        from bt_clutter.sim.viewer import log_camera, log_environment

        frame = self._last_frame or self.observe()
        log_environment(recorder, self.client, self.table, {k: b.body for k, b in self._bins.items()})
        log_camera(recorder, frame)
        self._log_images(recorder)
        self.log_tick(recorder)
        for name, value in self._counts_now().items():
            recorder.scalar(f"metrics/{name}", value)

    def _log_truth_bricks(self, recorder: Any) -> None:
        poses = np.array([np.concatenate(bb.pose(self.client)) for bb in self._bricks])
        last_recorder, last = getattr(self, "_truth_logged", (None, poses))
        if last_recorder is recorder and np.allclose(last, poses, atol=1e-4):
            return  # nothing moved since the last log
        self._truth_logged = (recorder, poses)
        centers, halves, quats, labels, colors = [], [], [], [], []
        for bb, pose in zip(self._bricks, poses, strict=True):
            if self._lost[bb.index]:
                continue
            # The body's own box, turned as it lies (an axis-aligned AABB would hide yaw
            # and show a tilted brick fatter than it is).
            centers.append(pose[:3])
            halves.append(np.array(bb.dims) / 2)
            quats.append(pose[3:])
            labels.append(f"brick {bb.index}: {bb.spec.color} {bb.spec.size}")
            colors.append([int(255 * c) for c in COLORS[bb.spec.color]])
        if centers:
            recorder.boxes("world/truth/bricks", np.array(centers), np.array(halves),
                           labels=labels, colors=np.array(colors, dtype=np.uint8),
                           quaternions=np.array(quats))
        else:
            recorder.clear("world/truth/bricks")

    # ------------------------------------------------------------------ for tests and oracles only

    def truth_bricks(self) -> list[BrickSpec]:
        """Current true poses as BrickSpecs (z above the table top). Tests/oracles only."""
        out = []
        for bb in self._bricks:
            pos, orn = bb.pose(self.client)
            out.append(BrickSpec(bb.spec.size, bb.spec.color, float(pos[0]), float(pos[1]),
                                 float(pos[2] - TABLE_TOP_Z), yaw_of(orn)))
        return out

    def truth_body_ids(self) -> list[int]:
        """pybullet body ids of the bricks, in scene order (to read segmentation masks)."""
        return [bb.body for bb in self._bricks]

    def truth_where(self) -> list[str]:
        """Per brick: ``lost``, ``bin:<label>``, ``table`` or ``transit``."""
        return [self._where(bb) for bb in self._bricks]

    def truth_gaps(self, max_distance: float) -> list[tuple[int, int, float]]:
        """``(i, j, distance)`` of every brick pair whose collision shapes come closer
        than ``max_distance`` (indices in scene order). Evaluation only."""
        out = []
        for a in self._bricks:
            for b in self._bricks[a.index + 1:]:
                pts = p.getClosestPoints(a.body, b.body, max_distance, physicsClientId=self.client)
                if pts:
                    out.append((a.index, b.index, float(min(c[8] for c in pts))))
        return out

    def truth_lowest_points(self) -> list[float]:
        """Height of each brick's lowest point above the table top. Evaluation only."""
        return [float(p.getAABB(bb.body, physicsClientId=self.client)[0][2]) - TABLE_TOP_Z
                for bb in self._bricks]

    def teleport_brick(self, index: int, pos: Sequence[float], yaw: float = 0.0) -> None:
        """Put brick ``index`` at ``pos`` (world frame, its centre) at rest. Tests only."""
        self._teleport_body(self._bricks[index].body, pos, yaw)


@register_world(
    "tabletop",
    params={
        "sort_by": Param(str, "color", "sort into one bin per colour or per size class",
                         choices=SORT_BY),
        "settle_time": Param(float, 0.25, "simulated seconds the bricks settle before the clock starts"),
        "sleep_resting": Param(bool, False, "put resting bricks to sleep after 0.3 s instead of "
                                            "Bullet's 2 s (faster at 36 bricks; changes the physics)"),
        "freeze_sorted": Param(bool, False, "make a brick that came to rest in a bin static "
                                            "(faster; changes the physics)"),
        "ik_path_step": Param(float, PATH_STEP, "metres between IK samples along the arm's "
                                                f"straight motions ({FAST_PATH_STEP} is faster)",
                              minimum=0.002, maximum=0.05),
        "ik_iterations": Param(int, IK_ITERATIONS, "iterations per IK round "
                                                   f"({FAST_IK_ITERATIONS} is faster)",
                               minimum=5, maximum=500),
        "depth_noise": Param(str, "none", "the head camera's depth noise: none (perfect "
                                          "depth) or kinect (a structured-light RGB-D camera; "
                                          "docs/methods/depth-noise.md)",
                             choices=tuple(MODELS)),
        "find_color": Param(str, None, "the colour of the brick a find task looks for: "
                                       "ground-truth metrics found_and_binned, "
                                       "other_bricks_moved (sim.find_metrics)",
                            choices=tuple(COLORS)),
        "find_size": Param(str, None, "its size class (with find_color)",
                           choices=tuple(BRICK_SIZES)),
    },
    provides=(HasArm,),
)
def make_tabletop(scene: Any, seed: int, gui: bool = False, **params: Any) -> TabletopWorld:
    """Pybullet table with Duplo bricks, bins beside it, a Franka Panda and a head camera."""
    resolved = resolve_scene(scene, seed)
    sort_by = params.pop("sort_by", None) or resolved.sort_by or "color"
    world = TabletopWorld(resolved.bricks, seed=seed, sort_by=sort_by, gui=gui, **params)
    world.scene_name = resolved.name
    return world
