"""The Franka Panda that primitives drive in the pybullet tabletop world.

A :class:`PandaRobot` lives on one pybullet client (never the global default
one). It controls the seven arm joints (0-6) and the two fingers (9, 10, tied
by a gear constraint as in pybullet's own Panda example) with position
control, and plans with inverse kinematics on link 11 (``panda_grasptarget``,
the point between the fingertips, ~7 mm above them).

Motions are generators: each ``next()`` advances the simulation by one
*control tick* of :data:`CONTROL_DT` seconds of simulated time (the physics
steps inside it advance the world's clock), so a behaviour-tree node can run
one control tick per tree tick::

    robot = world.robot
    yield from robot.open_gripper()
    yield from robot.move_to((0.5, 0.0, 0.10), yaw=0.3)        # straight line, top-down
    yield from robot.move_to((0.5, 0.0, 0.012), yaw=0.3, speed=0.08)
    yield from robot.close_gripper()
    width = robot.gripper_width()                              # sensed, metres

Three hand orientations, chosen per motion by ``approach``:

* ``"down"`` (default): top-down, fingers pointing at the table. ``yaw`` turns
  the hand about the vertical: the fingers close along the world direction
  ``(-sin yaw, cos yaw)``, so a brick whose long axis has angle ``yaw`` is
  grasped across its short side;
* ``"front"``: the gripper axis horizontal, approaching along +X (into a
  shelf). ``yaw`` turns the hand about that axis: at 0 the fingers close along
  Y (a front grasp), at pi/2 along Z (the hand edge-on, thin across Y, to push
  sideways)::

      yield from robot.move_to((0.45, 0.0, 0.70), approach="front")

* ``"front_pitched"``: the same, the gripper axis pitched down (about world Y,
  after the turn) by the robot's ``front_pitch`` at yaw 0 and ``edge_pitch``
  edge-on (:meth:`PandaRobot.pitch_at`). Why: with a level hand the Panda's
  wrist (joint 6) hangs 8.8 cm below the gripper axis, so reaching into a shelf
  a few centimetres above its support the wrist and forearm meet the support's
  front edge; pitched down the wrist rides above the axis and the forearm
  clears the edge, deeper into the shelf.

The gripper is symmetric, so yaw only matters modulo pi; it is normalised into
(-pi/2, pi/2]. Either way ``yaw`` is the hand's turn about its approach axis.

Every Cartesian motion is planned completely (IK along the whole path, on a
private kinematic copy of the arm in a second DIRECT client) before the robot
moves: a path that leaves the workspace or has no IK solution within
tolerance raises ``PrimitiveFailure(UNREACHABLE)`` on the first ``next()``,
with the robot still where it was. A robot given ``obstacles`` (static boxes it
knows a priori, e.g. a shelf's boards) keeps the copy among them and refuses
postures whose links come within :data:`OBSTACLE_MARGIN` of one, so a pose the
arm could only reach through the shelf is unreachable too. A motion that cannot settle at its goal
within :data:`SETTLE_TIMEOUT` simulated seconds raises ``TIMEOUT``.

The planning lives in two modules below this one: IK on the kinematic copy
(:mod:`bt_clutter.sim.panda_kinematics`) and straight-line paths on top of it
(:mod:`bt_clutter.sim.panda_paths`); this module drives the motors.
"""


from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator, Sequence
from typing import Protocol

import numpy as np
import pybullet as p
import pybullet_data

from bt_clutter.domain.gripper import PANDA_HAND, GripperGeometry
from bt_clutter.domain.tabletop import ROBOT_BASE_XYZ
from bt_clutter.domain.vectors import Point
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.sim.panda_kinematics import (
    ARM_JOINTS,
    ARM_LOWER,
    ARM_MAX_VELOCITY,
    ARM_UPPER,
    CONTROL_DT,
    EE_LINK,
    FINGER_JOINTS,
    FINGER_MAX,
    FRONT_APPROACHES,
    IK_ITERATIONS,
    PATH_STEP,
)
from bt_clutter.sim.panda_paths import DEFAULT_SPEED, SMOOTHSTEP_PEAK, PandaPaths, smoothstep

# Default physics step when the robot steps a client on its own (the world passes its own).
PHYSICS_DT = 1.0 / 240.0
# Arm torque limits (N m): Franka Emika's published Panda limits, as in the URDF.
ARM_FORCE = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
FINGER_FORCE = 2.0  # N per finger: light Duplos squeezed harder slip out of the solver
FINGER_SPEED = 0.12  # m/s per finger
# Home: the arm turned towards +Y, folded, hand down; out of the head camera's view
# (only the top of the shoulder shows, below the table's near edge).
HOME_Q = np.array([1.2, -0.4, 0.0, -2.4, 0.0, 1.8, math.pi / 4 + 1.2])
POSITION_TOLERANCE = 0.004  # m: a motion has arrived when the grasp target is this close
SETTLE_TIMEOUT = 1.5  # s of simulated time allowed to settle at a motion's goal
GRIPPER_TIMEOUT = 1.0  # s of simulated time for the fingers to open or close
POSITION_GAIN = 0.3
VELOCITY_GAIN = 1.0
_ARM_COMMAND: dict[str, list[float]] = {
    "forces": ARM_FORCE.tolist(), "positionGains": [POSITION_GAIN] * 7,
    "velocityGains": [VELOCITY_GAIN] * 7}
_ZERO_VELOCITIES = [0.0] * 7
# The gear constraint tying finger 10 to finger 9 (pybullet's Panda example values).
FINGER_GEAR_ERP = 0.1
FINGER_GEAR_FORCE = 50.0  # N
# Going home: lift straight up to this height above the table first (m), unless the
# hand is within LIFT_TOLERANCE of it already.
HOME_LIFT_HEIGHT = 0.15
LIFT_TOLERANCE = 0.01
# The arm is at home when every joint is within this of its home angle (rad).
HOME_TOLERANCE = 0.05
# A joint-space motion turning the base by more than this (rad) goes through the tuck
# posture (when the robot has one).
FOLD_TURN = 0.4
# Fingers have arrived within this (m) of their target width, or stalled (on an
# object) once they move less than FINGER_STALL_STEP per tick after FINGER_STALL_AFTER s.
FINGER_ARRIVED = 0.001
FINGER_STALL_STEP = 2e-4
FINGER_STALL_AFTER = 0.2


class GraspListener(Protocol):
    """What the world hears from the robot (it labels grasps from ground truth)."""

    def gripper_closed(self, grasp: bool) -> None: ...

    def gripper_opened(self) -> None: ...

    def control_tick(self) -> None: ...


class PandaRobot(PandaPaths):
    """A Franka Panda on pybullet client ``client``; see the module docstring.

    ``step`` performs one physics step of the world (and advances its clock);
    without it the robot steps ``client`` itself. ``listener`` (the world) is
    told about gripper closes/opens and every control tick. ``bins`` and
    ``sort_by`` are a priori task knowledge the world fills in (label -> drop
    position above the bin, and the property sorted by). ``front_pitch`` /
    ``edge_pitch``: how far (rad) the front hand points down for a grasp / turned
    edge-on (:meth:`pitch_at`). ``obstacles``: static boxes ``(half_extents,
    centre)`` known a priori, kept clear by every planned posture (module docstring).
    ``path_step`` (m between IK samples along a straight motion) and
    ``ik_iterations`` (per IK round) trade planning time for a denser check: an
    open tabletop can take coarser values than the shelf's boards.
    """

    def __init__(
        self,
        client: int,
        *,
        base_position: Point = ROBOT_BASE_XYZ,
        step: Callable[[], None] | None = None,
        physics_dt: float = PHYSICS_DT,
        listener: GraspListener | None = None,
        home_q: Point = HOME_Q,
        tuck_q: Point | None = None,
        front_pitch: float = 0.0,
        edge_pitch: float = 0.0,
        obstacles: Sequence[tuple[Point, Point]] = (),
        path_step: float = PATH_STEP,
        ik_iterations: int = IK_ITERATIONS,
    ) -> None:
        self.client = client
        self.path_step = float(path_step)
        self.ik_iterations = int(ik_iterations)
        self.base_position = np.asarray(base_position, dtype=float)
        self.physics_dt = float(physics_dt)
        self.steps_per_tick = max(1, round(CONTROL_DT / self.physics_dt))
        self._step_fn = step
        self.listener = listener
        self.home_q = np.asarray(home_q, dtype=float)
        # Joint-space motions that turn the base far go through this folded posture (see
        # move_joints): a turning arm sweeps its hand around a circle, through a shelf.
        self.tuck_q = None if tuck_q is None else np.asarray(tuck_q, dtype=float)
        self.bins: dict[str, np.ndarray] = {}
        self.sort_by: str = "color"
        self.gripper: GripperGeometry = PANDA_HAND
        self.body = self._load(client)
        c = p.createConstraint(
            self.body, 9, self.body, 10, jointType=p.JOINT_GEAR, jointAxis=[1, 0, 0],
            parentFramePosition=[0, 0, 0], childFramePosition=[0, 0, 0],
            physicsClientId=client,
        )
        p.changeConstraint(c, gearRatio=-1, erp=FINGER_GEAR_ERP, maxForce=FINGER_GEAR_FORCE,
                           physicsClientId=client)
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            p.changeDynamics(self.body, j, linearDamping=0.0, angularDamping=0.0,
                             physicsClientId=client)
        self._reset_arm(self.home_q, FINGER_MAX)
        self._finger_target = FINGER_MAX
        self._hold(self.home_q)
        self._command_fingers(FINGER_MAX, FINGER_FORCE)
        # A kinematic copy for IK and forward kinematics: planning never touches the world.
        self._shadow = p.connect(p.DIRECT)
        self._shadow_body = self._load(self._shadow)
        self.front_pitch = float(front_pitch)
        self.edge_pitch = float(edge_pitch)
        self.obstacles = [(tuple(float(v) for v in h), tuple(float(v) for v in c))
                          for h, c in obstacles]
        self._obstacle_bodies = [self._shadow_box(h, c) for h, c in self.obstacles]
        self._closed = False


    # ------------------------------------------------------------------ setup

    def _load(self, client: int) -> int:
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        return p.loadURDF("franka_panda/panda.urdf", self.base_position.tolist(), [0, 0, 0, 1],
                          useFixedBase=True, physicsClientId=client)


    def _reset_arm(self, q: Point, finger: float) -> None:
        for j, v in zip(ARM_JOINTS, q, strict=True):
            p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.client)
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, float(finger), 0.0, physicsClientId=self.client)


    def close(self) -> None:
        """Disconnect the private kinematics client (the world disconnects its own)."""
        if self._shadow is not None and self._shadow >= 0:
            with contextlib.suppress(p.error):
                p.disconnect(physicsClientId=self._shadow)
            self._shadow = -1


    # ------------------------------------------------------------------ sensing

    def joint_positions(self) -> np.ndarray:
        """Sensed arm joint angles (7,)."""
        states = p.getJointStates(self.body, ARM_JOINTS, physicsClientId=self.client)
        return np.array([s[0] for s in states])


    def gripper_width(self) -> float:
        """Sensed distance between the fingers' inner faces, metres (0 closed .. 0.08 open)."""
        states = p.getJointStates(self.body, FINGER_JOINTS, physicsClientId=self.client)
        return float(states[0][0] + states[1][0])


    def ee_pose(self, approach: str = "down") -> tuple[np.ndarray, float]:
        """Sensed grasp-target position (3,) and the hand's yaw about its ``approach``
        axis (see module docstring)."""
        ls = p.getLinkState(self.body, EE_LINK, computeForwardKinematics=True,
                            physicsClientId=self.client)
        return np.array(ls[4]), self._yaw_of(ls[5], approach)


    # ------------------------------------------------------------------ low-level control

    def _physics_step(self) -> None:
        if self._step_fn is not None:
            self._step_fn()
        else:
            p.stepSimulation(physicsClientId=self.client)


    def _end_tick(self) -> None:
        if self.listener is not None:
            self.listener.control_tick()


    def _command_arm(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        # Called once per physics step while the arm moves: the constant lists are
        # built once (_ARM_COMMAND), and ``tolist`` gives the same floats as a loop.
        p.setJointMotorControlArray(
            self.body, ARM_JOINTS, p.POSITION_CONTROL,
            targetPositions=np.asarray(q, dtype=float).tolist(),
            targetVelocities=_ZERO_VELOCITIES if qd is None else np.asarray(qd, dtype=float).tolist(),
            physicsClientId=self.client, **_ARM_COMMAND,
        )


    def _command_fingers(self, each: float, force: float) -> None:
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(self.body, j, p.POSITION_CONTROL, targetPosition=float(each),
                                    force=float(force), maxVelocity=FINGER_SPEED,
                                    physicsClientId=self.client)


    def _hold(self, q: np.ndarray) -> None:
        self._target_q = np.asarray(q, dtype=float).copy()
        self._command_arm(self._target_q)


    def _tick(self) -> None:
        """One control tick holding the current targets."""
        for _ in range(self.steps_per_tick):
            self._physics_step()
        self._end_tick()


    def halt(self) -> None:
        """Stop where the arm is now and hold that pose (fingers keep their command)."""
        self._hold(self.joint_positions())


    def wait(self, seconds: float) -> Iterator[None]:
        """Hold the current targets for ``seconds`` of simulated time."""
        for _ in range(max(1, math.ceil(seconds / CONTROL_DT - 1e-9))):
            self._tick()
            yield


    # ------------------------------------------------------------------ motions

    def _follow(self, traj: np.ndarray, goal: np.ndarray | None) -> Iterator[None]:
        """Execute a joint trajectory tick by tick, then settle at ``goal`` (grasp-target pos)."""
        n = self.steps_per_tick
        fractions = (np.arange(n, dtype=float) + 1.0)[:, None] / n  # (i + 1) / n, as before
        for k in range(len(traj) - 1):
            qa, qb = traj[k], traj[k + 1]
            qd = (qb - qa) / CONTROL_DT
            targets = qa + fractions * (qb - qa)  # this tick's per-step targets at once
            for target in targets:
                self._target_q = target
                self._command_arm(target, qd)
                self._physics_step()
            self._end_tick()
            yield
        self._hold(traj[-1])
        if goal is None:
            return
        waited = 0.0
        while True:
            pos, _ = self.ee_pose()
            err = float(np.linalg.norm(pos - goal))
            if err <= POSITION_TOLERANCE:
                return
            if waited >= SETTLE_TIMEOUT - 1e-9:
                raise PrimitiveFailure(
                    FailureReason.TIMEOUT,
                    f"arm did not reach ({goal[0]:.3f}, {goal[1]:.3f}, {goal[2]:.3f}) within "
                    f"{SETTLE_TIMEOUT} s (off by {err * 1000:.1f} mm)",
                )
            self._tick()
            waited += CONTROL_DT
            yield


    def move_to(self, pos: Point, yaw: float = 0.0, speed: float = DEFAULT_SPEED,
                approach: str = "down") -> Iterator[None]:
        """Move the grasp target in a straight line to ``pos``, the hand at ``approach``
        (top-down by default) and ``yaw``."""
        yield from self.move_through([pos], yaw, speed, approach)


    def move_through(self, waypoints: Sequence[Point],
                     yaw: float | Point = 0.0,
                     speed: float = DEFAULT_SPEED, approach: str = "down") -> Iterator[None]:
        """Straight lines through ``waypoints`` (one yaw for all, or one per waypoint).

        A front-hand line the current posture cannot follow (the level hand's IK has
        several families, each ending at joint limits somewhere) is planned backwards
        from its end instead: when the posture that gives at the start differs from the
        current one by a reconfiguration that keeps the hand within
        :data:`REPOSTURE_DRIFT` of where it is, the arm first moves to it."""
        try:
            traj = self.plan_path(waypoints, yaw, speed, approach)
        except PrimitiveFailure as failure:
            if approach not in FRONT_APPROACHES or failure.reason != FailureReason.UNREACHABLE:
                raise
            traj = self._plan_from_the_end(waypoints, yaw, speed, failure, approach=approach)
        yield from self._follow(traj, np.asarray(waypoints[-1], dtype=float))


    def tucked(self, like: np.ndarray) -> np.ndarray:
        """The tuck posture with the base and the hand's roll of ``like``."""
        assert self.tuck_q is not None
        q = self.tuck_q.copy()
        q[0], q[6] = like[0], like[6]
        return q


    def move_joints(self, q: Point, speed_scale: float = 0.5) -> Iterator[None]:
        """Joint-space motion to ``q`` (smooth; joints at most ``speed_scale`` of their limit).

        With a ``tuck_q`` posture, a motion turning the base by more than
        :data:`FOLD_TURN` folds the arm into it first (at the current base angle),
        turns folded, and unfolds at the goal's base angle: the hand keeps close to
        the base instead of sweeping a wide arc."""
        goal_q = np.asarray(q, dtype=float)
        now = self.joint_positions()
        if self.tuck_q is not None and abs(float(goal_q[0] - now[0])) > FOLD_TURN:
            for via in (self.tucked(now), self.tucked(goal_q)):
                if float(np.max(np.abs(via - self.joint_positions()))) > HOME_TOLERANCE:
                    yield from self._move_joints(via, speed_scale)
        yield from self._move_joints(goal_q, speed_scale)


    def _move_joints(self, q: Point, speed_scale: float) -> Iterator[None]:
        q0 = self.joint_positions()
        q1 = np.clip(np.asarray(q, dtype=float), ARM_LOWER, ARM_UPPER)
        span = np.abs(q1 - q0) / (ARM_MAX_VELOCITY * speed_scale)
        duration = max(CONTROL_DT, SMOOTHSTEP_PEAK * float(span.max()))
        n_ticks = max(1, int(math.ceil(duration / CONTROL_DT - 1e-9)))
        u = smoothstep(np.arange(n_ticks + 1) / n_ticks)
        traj = q0[None, :] + u[:, None] * (q1 - q0)[None, :]
        goal, _ = self.forward_kinematics(q1)
        yield from self._follow(traj, goal)


    def transit_to(self, pos: Point, yaw: float = 0.0,
                   speed_scale: float = 0.5, approach: str = "down") -> Iterator[None]:
        """Joint-space motion to a hand pose (the hand's path is not straight: use it
        high above the table or clear of the shelf, e.g. between home, pre-grasp poses
        and bins)."""
        target = np.asarray(pos, dtype=float)
        self._check_target(target, approach)
        q = self.solve_ik(target, yaw, approach=approach)
        if q is None:
            raise PrimitiveFailure(
                FailureReason.UNREACHABLE,
                f"no IK solution at ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f})",
            )
        yield from self.move_joints(q, speed_scale)


    def go_home(self, lift_to: float = HOME_LIFT_HEIGHT) -> Iterator[None]:
        """Lift straight up (if low), then move in joint space to the home pose out of view."""
        pos, yaw = self.ee_pose()
        if pos[2] < lift_to - LIFT_TOLERANCE and self.in_workspace((pos[0], pos[1], lift_to)):
            try:
                traj = self.plan_path([(pos[0], pos[1], lift_to)], yaw, DEFAULT_SPEED)
            except PrimitiveFailure:
                traj = None
            if traj is not None:
                yield from self._follow(traj, np.array([pos[0], pos[1], lift_to]))
        yield from self.move_joints(self.home_q)


    def at_home(self, tolerance: float = HOME_TOLERANCE) -> bool:
        return bool(np.max(np.abs(self.joint_positions() - self.home_q)) < tolerance)


    # ------------------------------------------------------------------ gripper

    def _move_fingers(self, each: float, force: float) -> Iterator[None]:
        self._finger_target = each
        self._command_fingers(each, force)
        waited = 0.0
        last = self.gripper_width()
        while waited < GRIPPER_TIMEOUT - 1e-9:
            self._tick()
            waited += CONTROL_DT
            yield
            width = self.gripper_width()
            if abs(width - 2 * each) < FINGER_ARRIVED or (
                    waited >= FINGER_STALL_AFTER and abs(width - last) < FINGER_STALL_STEP):
                return
            last = width


    def open_gripper(self, width: float | None = None) -> Iterator[None]:
        """Open the fingers to ``width`` between them (default fully, 8 cm): a grasp in
        clutter, or between neighbours on a shelf, approaches with the gap it needs."""
        was_closed = self._closed
        self._closed = False
        if was_closed and self.listener is not None:
            self.listener.gripper_opened()
        each = FINGER_MAX if width is None else float(np.clip(width / 2.0, 0.0, FINGER_MAX))
        yield from self._move_fingers(each, FINGER_FORCE)


    def close_gripper(self, grasp: bool = True) -> Iterator[None]:
        """Close the fingers until they stop (on an object or each other).

        ``grasp=False`` closes them to push with (not counted as a pickup attempt).
        """
        yield from self._move_fingers(0.0, FINGER_FORCE)
        self._closed = True
        if self.listener is not None:
            self.listener.gripper_closed(grasp)


    @property
    def fingers_closed(self) -> bool:
        return self._closed

