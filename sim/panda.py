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
from bt_clutter.domain.tabletop import REACH_RADIUS, ROBOT_BASE_XYZ, TABLE_TOP_Z
from bt_clutter.domain.vectors import Point
from bt_clutter.primitive import FailureReason, PrimitiveFailure

# Simulated seconds per control tick: one ``next()`` of a motion generator.
# 0.1 s keeps an 18-brick sorting episode at a few thousand tree ticks.
CONTROL_DT = 0.1
# Default physics step when the robot steps a client on its own (the world passes its own).
PHYSICS_DT = 1.0 / 240.0

# Joint and link indices of pybullet_data's franka_panda/panda.urdf.
ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS = (9, 10)
EE_LINK = 11  # panda_grasptarget
# Arm joint limits (rad), velocity limits (rad/s) and torque limits (N m): Franka
# Emika's published Panda limits, as in the URDF.
ARM_LOWER = np.array([-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671])
ARM_UPPER = np.array([2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671])
ARM_MAX_VELOCITY = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
ARM_FORCE = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
FINGER_MAX = PANDA_HAND.finger_travel  # each finger opens 0..4 cm: gripper width 0..8 cm
FINGER_FORCE = 2.0  # N per finger: light Duplos squeezed harder slip out of the solver
FINGER_SPEED = 0.12  # m/s per finger

# Posture the IK null space pulls towards (elbow up, hand down).
REST_Q = np.array([0.0, -0.35, 0.0, -2.45, 0.0, 2.1, math.pi / 4])
# Home: the arm turned towards +Y, folded, hand down; out of the head camera's view
# (only the top of the shoulder shows, below the table's near edge).
HOME_Q = np.array([1.2, -0.4, 0.0, -2.4, 0.0, 1.8, math.pi / 4 + 1.2])
# IK seeds for targets far from the base (outstretched) and near it (folded).
EXTENDED_Q = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 1.8, math.pi / 4])
FOLDED_Q = np.array([0.0, 0.25, 0.0, -2.85, 0.0, 3.1, math.pi / 4])

# Cartesian workspace of the grasp target (world frame). Below MIN_Z the fingertips
# would dig into the table.
WORKSPACE_MIN_Z = TABLE_TOP_Z + 0.006  # m
WORKSPACE_MAX_Z = 0.75
WORKSPACE_MIN_RADIUS = 0.22  # horizontal distance from the base axis

DEFAULT_SPEED = 0.30  # m/s, average along a straight line
ANGULAR_SPEED = 1.5  # rad/s, hand yaw
POSITION_TOLERANCE = 0.004  # m: a motion has arrived when the grasp target is this close
IK_TOLERANCE = 0.0015  # m: an IK solution must reach its point this closely
IK_ANGLE_TOLERANCE = 0.02  # rad
# Joint limits as pybullet's IK takes them (seven arm joints, then the two fingers).
_IK_LOWER = [*ARM_LOWER, 0.0, 0.0]
_IK_UPPER = [*ARM_UPPER, FINGER_MAX, FINGER_MAX]
_IK_RANGES = [u - lo for u, lo in zip(_IK_UPPER, _IK_LOWER, strict=True)]
IK_ITERATIONS = 60  # pybullet's damped least squares: iterations per IK round
IK_RESIDUAL = 1e-6  # m: a round stops once this close (seldom: the iteration limit ends most)
SETTLE_TIMEOUT = 1.5  # s of simulated time allowed to settle at a motion's goal
GRIPPER_TIMEOUT = 1.0  # s of simulated time for the fingers to open or close
PATH_STEP = 0.01  # m between IK samples along a path (continuity check)
POSITION_GAIN = 0.3
VELOCITY_GAIN = 1.0
_ARM_COMMAND: dict[str, list[float]] = {
    "forces": ARM_FORCE.tolist(), "positionGains": [POSITION_GAIN] * 7,
    "velocityGains": [VELOCITY_GAIN] * 7}
_ZERO_VELOCITIES = [0.0] * 7
# The gear constraint tying finger 10 to finger 9 (pybullet's Panda example values).
FINGER_GEAR_ERP = 0.1
FINGER_GEAR_FORCE = 50.0  # N
# The grasp target may go this far (m) beyond the pickable radius (ends of pushes).
REACH_SLACK = 0.04
# IK scoring: metres of position error one radian of orientation error is worth.
IK_ANGLE_WEIGHT = 0.05
# Densest IK sampling of a rotation along a path (rad between samples).
PATH_ANGLE_STEP = 0.05
# A jump of any joint larger than this (rad) between path samples breaks continuity.
MAX_JOINT_JUMP = 0.5
# Trajectories keep every joint below this fraction of its velocity limit, stretching
# the timing by this margin when one would exceed it.
JOINT_SPEED_FRACTION = 0.8
TIMING_STRETCH = 1.05
# A smoothstep profile peaks at 1.5x its average speed: joint motions last this much
# longer than the slowest joint's distance over its allowed speed.
SMOOTHSTEP_PEAK = 1.5
# Going home: lift straight up to this height above the table first (m), unless the
# hand is within LIFT_TOLERANCE of it already.
HOME_LIFT_HEIGHT = 0.15
LIFT_TOLERANCE = 0.01
# The arm is at home when every joint is within this of its home angle (rad).
HOME_TOLERANCE = 0.05
# A front-hand line planned from its end may start with a reconfiguration of the arm
# that moves the hand at most this far (m), at this fraction of the joints' speed limits.
REPOSTURE_DRIFT = 0.05
REPOSTURE_SPEED = 0.3
# A joint-space motion turning the base by more than this (rad) goes through the tuck
# posture (when the robot has one).
FOLD_TURN = 0.4
# Fingers have arrived within this (m) of their target width, or stalled (on an
# object) once they move less than FINGER_STALL_STEP per tick after FINGER_STALL_AFTER s.
FINGER_ARRIVED = 0.001
FINGER_STALL_STEP = 2e-4
FINGER_STALL_AFTER = 0.2

TOP_DOWN_ROLL = math.pi
APPROACHES = ("down", "front", "front_pitched")
FRONT_APPROACHES = ("front", "front_pitched")
# The front hand at yaw 0: gripper axis (link 11's z) along +X, fingers closing along Y.
FRONT_EULER = (math.pi, -math.pi / 2, 0.0)
# IK seeds of the front hand. First, postures of one IK family that reaches every
# level-hand pose at shelf height (x 0.28-0.70, 0.64-0.74 m high) continuously along
# straight lines, found by searching random seeds: for a target at lateral offset y
# (metres, y <= 0; y > 0 mirrored about the XZ plane) the posture at x ~0.5.
FRONT_FAMILY_Y = np.array([-0.36, -0.18, 0.0])
FRONT_FAMILY_Q = np.array([[1.17, -1.32, -1.12, -1.88, -1.27, 2.81, 0.88],
                           [0.68, -0.69, -0.78, -2.31, 0.11, 3.36, 0.22],
                           [0.0, -0.69, 0.0, -2.31, 0.0, 3.36, math.pi / 4]])
# Then, as fallbacks, the arm turned towards the target and folded so the hand points
# along +X, by horizontal distance from the base (shoulder, elbow and wrist pitch from
# a forward-kinematics sweep for a level hand at shelf height).
FRONT_SEED_RADII = np.array([0.40, 0.49, 0.59, 0.69, 0.77])
FRONT_SEED_SHOULDER = np.array([-0.9, -0.6, -0.3, 0.0, 0.3])
FRONT_SEED_ELBOW = np.array([-2.5, -2.3, -2.1, -1.7, -1.3])
FRONT_SEED_WRIST = np.array([3.15, 3.3, 3.4, 3.25, 3.15])
# The current posture seeds a front pose first when its hand is within this angle (rad).
FRONT_SEED_ANGLE = 0.6
# Front-hand seeds for a pitched hand: the level postures with the wrist (joint 6)
# turned by these multiples of the pitch.
FRONT_PITCH_WRIST = (-1.0, 1.0, 0.0)
# front_reach_x: a straight-line scan whose posture runs out this far (m) in from its start
# or more tries planning from the end, for at most this many further steps.
REACH_RETRY_DEPTH = 0.15
REACH_RETRIES = 3
# Postures whose links come closer than this (m) to a known obstacle are refused.
OBSTACLE_MARGIN = 0.004

# Variants of the fallback posture, as (joint 2 and joint 4 turned by these fractions of
# the base's turn, plus joint 4 rolled by this many radians).
FRONT_SEED_VARIANTS = ((0.0, 0.0, 0.0), (0.0, -1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 0.9),
                       (0.0, 0.0, -0.9), (-1.0, 0.0, 0.9), (-1.0, 0.0, -0.9))


class GraspListener(Protocol):
    """What the world hears from the robot (it labels grasps from ground truth)."""

    def gripper_closed(self, grasp: bool) -> None: ...

    def gripper_opened(self) -> None: ...

    def control_tick(self) -> None: ...


def normalize_yaw(yaw: float) -> float:
    """``yaw`` modulo pi, in (-pi/2, pi/2] (the gripper is symmetric)."""
    y = math.fmod(float(yaw), math.pi)
    if y <= -math.pi / 2:
        y += math.pi
    elif y > math.pi / 2:
        y -= math.pi
    return y


def top_down_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Orientation of the grasp target pointing down, fingers closing along (-sin yaw, cos yaw)."""
    x, y, z, w = p.getQuaternionFromEuler((TOP_DOWN_ROLL, 0.0, float(yaw)))
    return x, y, z, w


def hand_quaternion(yaw: float, approach: str = "down",
                    pitch: float = 0.0) -> tuple[float, float, float, float]:
    """Orientation of the grasp target for ``approach`` and ``yaw`` (module docstring); a
    front hand is pitched down by ``pitch`` (rad) about world Y after turning ``yaw``."""
    if approach == "down":
        return top_down_quaternion(yaw)
    if approach not in FRONT_APPROACHES:
        raise ValueError(f"approach must be one of {APPROACHES}, got {approach!r}")
    turn = (math.sin(yaw / 2.0), 0.0, 0.0, math.cos(yaw / 2.0))  # about world X
    _, quat = p.multiplyTransforms((0, 0, 0), turn, (0, 0, 0),
                                   p.getQuaternionFromEuler(FRONT_EULER))
    if pitch:
        down = (0.0, math.sin(pitch / 2.0), 0.0, math.cos(pitch / 2.0))  # about world Y
        _, quat = p.multiplyTransforms((0, 0, 0), down, (0, 0, 0), quat)
    x, y, z, w = quat
    return x, y, z, w


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def _angle_between(qa: Point, qb: Point) -> float:
    d = abs(float(np.dot(np.asarray(qa), np.asarray(qb))))
    return 2.0 * math.acos(min(1.0, d))


def _slerp(qa: np.ndarray, qb: np.ndarray, t: float) -> np.ndarray:
    d = float(np.dot(qa, qb))
    if d < 0.0:
        qb, d = -qb, -d
    if d > 0.9995:
        q = qa + t * (qb - qa)
        return q / np.linalg.norm(q)
    theta = math.acos(d)
    s = math.sin(theta)
    return (math.sin((1 - t) * theta) * qa + math.sin(t * theta) * qb) / s


class PandaRobot:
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

    def _shadow_box(self, half: Sequence[float], center: Sequence[float]) -> int:
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half),
                                     physicsClientId=self._shadow)
        return p.createMultiBody(0.0, col, basePosition=list(center),
                                 physicsClientId=self._shadow)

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

    def _yaw_of(self, quat: Point, approach: str = "down") -> float:
        m = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        if approach in FRONT_APPROACHES:
            # The fingers' closing axis, turned about the gripper axis from -Y towards the
            # axis' "up" (gripper axis x Y: +Z for a level hand, whatever the pitch).
            up = np.cross(m[:, 2], [0.0, 1.0, 0.0])
            up /= max(float(np.linalg.norm(up)), 1e-9)
            return normalize_yaw(math.atan2(-float(m[:, 1] @ up), -m[1, 1]))
        return normalize_yaw(math.atan2(m[1, 0], m[0, 0]))

    def pitch_at(self, yaw: float, approach: str = "front_pitched") -> float:
        """How far the hand points down at ``yaw``: for ``front_pitched``, ``front_pitch``
        at yaw 0 (a grasp), ``edge_pitch`` turned edge-on (yaw pi/2, a push), in between
        for turns between; 0 for every other approach."""
        if approach != "front_pitched":
            return 0.0
        c2 = math.cos(float(yaw)) ** 2
        return self.front_pitch * c2 + self.edge_pitch * (1.0 - c2)

    def _quaternion(self, yaw: float, approach: str) -> tuple[float, float, float, float]:
        return hand_quaternion(yaw, approach, self.pitch_at(yaw, approach))

    def collides(self, q: Point) -> bool:
        """Whether arm joints ``q`` bring a link within :data:`OBSTACLE_MARGIN` of a known
        obstacle (on the kinematic copy: no effect on the world)."""
        if not self._obstacle_bodies:
            return False
        self._shadow_set(np.asarray(q, dtype=float))
        return any(p.getClosestPoints(self._shadow_body, body, OBSTACLE_MARGIN,
                                      physicsClientId=self._shadow)
                   for body in self._obstacle_bodies)

    # ------------------------------------------------------------------ kinematics (shadow)

    def _shadow_set(self, q: np.ndarray) -> None:
        p.resetJointStatesMultiDof(self._shadow_body, ARM_JOINTS, [[float(v)] for v in q],
                                   physicsClientId=self._shadow)

    def _shadow_fk(self, q: np.ndarray) -> tuple[np.ndarray, tuple[float, ...]]:
        self._shadow_set(q)
        ls = p.getLinkState(self._shadow_body, EE_LINK, computeForwardKinematics=True,
                            physicsClientId=self._shadow)
        return np.array(ls[4]), tuple(ls[5])

    def forward_kinematics(self, q: Point) -> tuple[np.ndarray, float]:
        """Grasp-target position and yaw for arm joints ``q`` (no effect on the world)."""
        pos, quat = self._shadow_fk(np.asarray(q, dtype=float))
        return pos, self._yaw_of(quat)

    def _solve_ik(self, pos: np.ndarray, quat: Point, seed: np.ndarray,
                  rest: np.ndarray | None = None, rounds: int = 6) -> np.ndarray | None:
        """Joint angles putting the grasp target at ``pos``/``quat``, found from ``seed`` with
        the null space pulled towards ``rest``; None when not within tolerance."""
        q = np.asarray(seed, dtype=float).copy()
        rest_q = 0.5 * q + 0.5 * REST_Q if rest is None else np.asarray(rest, dtype=float)
        rest_list = list(rest_q) + [0.0, 0.0]
        target, target_quat = pos.tolist(), list(quat)
        best: tuple[float, np.ndarray, float, float] | None = None  # score, q, err, ang
        for _ in range(rounds):
            self._shadow_set(q)
            sol = p.calculateInverseKinematics(
                self._shadow_body, EE_LINK, target, target_quat,
                lowerLimits=_IK_LOWER, upperLimits=_IK_UPPER, jointRanges=_IK_RANGES,
                restPoses=rest_list, maxNumIterations=self.ik_iterations,
                residualThreshold=IK_RESIDUAL, physicsClientId=self._shadow,
            )
            q = np.clip(np.array(sol[:7]), ARM_LOWER, ARM_UPPER)
            got_pos, got_quat = self._shadow_fk(q)
            err = float(np.linalg.norm(got_pos - pos))
            ang = _angle_between(got_quat, quat)
            score = err + IK_ANGLE_WEIGHT * ang
            if best is None or score < best[0]:
                best = (score, q.copy(), err, ang)
            if err < IK_TOLERANCE / 3 and ang < IK_ANGLE_TOLERANCE / 3:
                return q
        assert best is not None
        _, q, err, ang = best
        return q if err <= IK_TOLERANCE and ang <= IK_ANGLE_TOLERANCE else None

    def facing_seed(self, pos: Point, yaw: float = 0.0,
                    posture: np.ndarray = REST_Q) -> np.ndarray:
        """``posture`` (default :data:`REST_Q`) turned towards ``pos`` with the hand at ``yaw``."""
        q = np.asarray(posture, dtype=float).copy()
        q[0] = math.atan2(float(pos[1]) - self.base_position[1], float(pos[0]) - self.base_position[0])
        q[6] = math.pi / 4 + q[0] - normalize_yaw(yaw)
        # Keep the wrist inside its range (yaw is only defined modulo pi).
        while q[6] > ARM_UPPER[6]:
            q[6] -= math.pi
        while q[6] < ARM_LOWER[6]:
            q[6] += math.pi
        return q

    def front_seeds(self, pos: Point, yaw: float = 0.0,
                    approach: str = "front") -> list[np.ndarray]:
        """IK seeds for a front pose at ``pos``: the reaching family's posture for its
        lateral offset (:data:`FRONT_FAMILY_Q`), then the front posture for its distance
        from the base turned towards it, in each of :data:`FRONT_SEED_VARIANTS`."""
        dx = float(pos[0]) - self.base_position[0]
        dy = float(pos[1]) - self.base_position[1]
        r, turn = math.hypot(dx, dy), math.atan2(dy, dx)
        family = np.array([np.interp(-abs(dy), FRONT_FAMILY_Y, FRONT_FAMILY_Q[:, j])
                           for j in range(7)])
        if dy > 0:  # mirrored: the joints turning about vertical axes change sign
            family[[0, 2, 4]] *= -1.0
            family[6] = math.pi / 2 - family[6]
        base = np.array([turn, np.interp(r, FRONT_SEED_RADII, FRONT_SEED_SHOULDER), 0.0,
                         np.interp(r, FRONT_SEED_RADII, FRONT_SEED_ELBOW), 0.0,
                         np.interp(r, FRONT_SEED_RADII, FRONT_SEED_WRIST), 0.0])
        postures = [family]
        for j2, j4, roll in FRONT_SEED_VARIANTS:
            q = base.copy()
            q[2], q[4] = turn * j2, turn * j4 + roll
            q[6] = math.pi / 4
            postures.append(q)
        pitch = self.pitch_at(yaw, approach)
        if pitch:
            postures = [v for q in postures for v in self._pitched(q, pitch)]
        seeds = []
        for q in postures:
            for wrap in (0.0, -math.pi, math.pi):  # joint 7 is the hand's turn about its axis
                q6 = float(q[6]) + yaw + wrap
                if ARM_LOWER[6] <= q6 <= ARM_UPPER[6]:
                    s = q.copy()
                    s[6] = q6
                    seeds.append(s)
        return seeds

    @staticmethod
    def _pitched(q: np.ndarray, pitch: float) -> list[np.ndarray]:
        """A level-hand seed posture with the wrist turned by each of
        :data:`FRONT_PITCH_WRIST` times ``pitch``."""
        out = []
        for k in FRONT_PITCH_WRIST:
            s = q.copy()
            s[5] = float(np.clip(s[5] + k * pitch, ARM_LOWER[5], ARM_UPPER[5]))
            out.append(s)
        return out

    def solve_ik(self, pos: Point, yaw: float = 0.0, seed: Point | None = None,
                 approach: str = "down") -> np.ndarray | None:
        """Arm joints for a pose of the hand (tried from ``seed``/the current posture, then
        from postures facing the target, for ``yaw`` and the equivalent ``yaw + pi``);
        None when unreachable. No effect on the world."""
        target = np.asarray(pos, dtype=float)
        if not self.in_workspace(target):
            return None
        found = self._solve_pose(target, yaw, seed, approach)
        return None if found is None else found[0]

    def _solve_pose(self, target: np.ndarray, yaw: float, seed: Point | None = None,
                    approach: str = "down") -> tuple[np.ndarray, np.ndarray] | None:
        """(joints, quaternion reached) for a pose at ``yaw`` or ``yaw + pi``."""
        first = self.joint_positions() if seed is None else np.asarray(seed, dtype=float)
        y0 = normalize_yaw(yaw)
        for y in (y0, y0 - math.pi if y0 > 0 else y0 + math.pi):
            quat = self._quaternion(y, approach)
            if approach in FRONT_APPROACHES:
                # The null space pulls towards each seed itself (the top-down rest
                # posture would fold the wrist away from a level hand). The current
                # posture seeds first only when its hand is level already: from a
                # top-down posture IK lands in a twisted family that cannot reach far.
                _, first_quat = self._shadow_fk(first)
                level = _angle_between(first_quat, quat) < FRONT_SEED_ANGLE
                for s in [first] * level + self.front_seeds(target, y, approach):
                    q = self._solve_ik(target, quat, s, rest=s)
                    if q is not None and not self.collides(q):
                        return q, np.asarray(quat)
                continue
            attempts = [first] + [self.facing_seed(target, y, posture)
                                  for posture in (REST_Q, FOLDED_Q, EXTENDED_Q)]
            for s in attempts:
                q = self._solve_ik(target, quat, s)
                if q is not None and not self.collides(q):
                    return q, np.asarray(quat)
            # Near the base (within ~0.32 m) the null space pulled half-way to the
            # elbow-up rest posture drags IK out of the folded family it needs; with the
            # folded seed as its own rest it reaches down to the workspace's inner edge.
            s = self.facing_seed(target, y, FOLDED_Q)
            q = self._solve_ik(target, quat, s, rest=s)
            if q is not None and not self.collides(q):
                return q, np.asarray(quat)
        return None

    def front_reach_x(self, ys: Sequence[float] | np.ndarray, xs: Sequence[float] | np.ndarray,
                      zs: Sequence[float],
                      yaw: float = 0.0, approach: str = "front") -> np.ndarray:
        """Per lateral offset ``y``: the deepest ``x`` among ``xs`` (ascending) the front hand
        at ``yaw`` reaches at every height in ``zs`` along the straight line in from
        ``xs[0]`` (each pose collision-free, continuing the previous posture as
        :meth:`plan_path` does; where that ends, the lines further in planned from their
        end as :meth:`move_through` does), or NaN when not even ``xs[0]``; ``approach``
        is one of :data:`FRONT_APPROACHES`. The robot's own reach model (IK and its known
        obstacles); no effect on the world."""
        out = np.full(len(ys), np.nan)
        for i, y in enumerate(ys):
            deepest = np.inf
            for z in zs:
                start = np.array([xs[0], y, z], dtype=float)
                found = self._solve_pose(start, yaw, None, approach) if self.in_workspace(
                    start) else None
                if found is None:
                    deepest = -np.inf
                    break
                q, quat = found
                q_start, reached = q, xs[0]
                for x in xs[1:]:
                    pos = np.array([x, y, z], dtype=float)
                    sol = self._solve_ik(pos, quat, q, rest=q) if self.in_workspace(pos) else None
                    if (sol is None or np.max(np.abs(sol - q)) > MAX_JOINT_JUMP * 2
                            or self.collides(sol)):
                        break
                    q, reached = sol, x
                # The pitched hand's posture ran out inside the reach (not at a wall): a line
                # planned from its end may still go further (at most REACH_RETRIES steps
                # tried; the level hand's reach ends at the support's edge anyway).
                stuck = PrimitiveFailure(FailureReason.UNREACHABLE, "")
                further = [v for v in xs if v > reached][:REACH_RETRIES]
                if reached - xs[0] < REACH_RETRY_DEPTH or self.pitch_at(yaw, approach) == 0.0:
                    further = []
                for x in further:
                    try:
                        self._plan_from_the_end([(x, y, z)], yaw, DEFAULT_SPEED, stuck,
                                                start=q_start, approach=approach)
                    except PrimitiveFailure:
                        break
                    reached = x
                deepest = min(deepest, reached)
            if np.isfinite(deepest):
                out[i] = deepest
        return out

    def in_workspace(self, pos: Point) -> bool:
        """Whether a grasp-target position lies in the robot's allowed workspace."""
        x, y, z = (float(v) for v in pos)
        r = math.hypot(x - self.base_position[0], y - self.base_position[1])
        return (WORKSPACE_MIN_Z - 1e-9 <= z <= WORKSPACE_MAX_Z
                and WORKSPACE_MIN_RADIUS <= r <= REACH_RADIUS + REACH_SLACK)

    def can_reach(self, pos: Point, yaw: float = 0.0, approach: str = "down") -> bool:
        """IK feasibility of a hand pose; the simulation state is left unchanged."""
        return self.solve_ik(pos, yaw, approach=approach) is not None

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

    # ------------------------------------------------------------------ planning

    def _check_target(self, pos: np.ndarray) -> None:
        if not np.all(np.isfinite(pos)):
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"non-finite target {pos}")
        if not self.in_workspace(pos):
            r = math.hypot(pos[0] - self.base_position[0], pos[1] - self.base_position[1])
            raise PrimitiveFailure(
                FailureReason.UNREACHABLE,
                f"target ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f}) is outside the workspace "
                f"(z {WORKSPACE_MIN_Z:.3f}..{WORKSPACE_MAX_Z:.2f}, reach "
                f"{WORKSPACE_MIN_RADIUS:.2f}..{REACH_RADIUS + REACH_SLACK:.2f} m, here {r:.3f} m)",
            )

    def plan_path(self, waypoints: Sequence[Point], yaw: float | Point = 0.0,
                  speed: float = DEFAULT_SPEED, approach: str = "down",
                  start: Point | None = None) -> np.ndarray:
        """Joint trajectory (one row per control tick, first row = ``start``, by default the
        arm's posture now) along straight lines through ``waypoints`` with the hand at
        ``approach``/``yaw``; raises UNREACHABLE. No effect on the world."""
        pts = [np.asarray(w, dtype=float) for w in waypoints]
        if not pts:
            raise ValueError("no waypoints")
        yaws = ([float(yaw)] * len(pts) if np.ndim(yaw) == 0  # type: ignore[arg-type]
                else [float(v) for v in np.atleast_1d(yaw)])
        if len(yaws) != len(pts):
            raise ValueError("one yaw per waypoint expected")
        for w in pts:
            self._check_target(w)
        if speed <= 0:
            raise ValueError("speed must be positive")
        q0 = self.joint_positions() if start is None else np.asarray(start, dtype=float)
        start_pos, start_quat = self._shadow_fk(q0)
        nodes = [start_pos] + pts
        # Each waypoint's posture first (robust: several seeds, either equivalent yaw).
        goals = [q0]
        quats = [np.asarray(start_quat)]
        for w, yaw_w in zip(pts, yaws, strict=True):
            found = self._solve_pose(w, yaw_w, goals[-1], approach)
            if found is None:
                raise PrimitiveFailure(
                    FailureReason.UNREACHABLE,
                    f"no IK solution at ({w[0]:.3f}, {w[1]:.3f}, {w[2]:.3f})",
                )
            goals.append(found[0])
            quats.append(found[1])
        seg_len = np.array([np.linalg.norm(b - a) for a, b in zip(nodes[:-1], nodes[1:], strict=True)])
        seg_ang = np.array([_angle_between(a, b) for a, b in zip(quats[:-1], quats[1:], strict=True)])
        length = float(seg_len.sum())
        # Arc-length parameter that also gives rotation its share of time.
        seg_cost = np.maximum(seg_len / speed, seg_ang / ANGULAR_SPEED)
        total = float(seg_cost.sum())
        if total < 1e-6:
            return q0[None, :].copy()
        cum = np.concatenate([[0.0], np.cumsum(seg_cost)])

        def pose_at(u: float) -> tuple[np.ndarray, np.ndarray]:
            c = u * total
            i = int(np.clip(np.searchsorted(cum, c, side="right") - 1, 0, len(seg_cost) - 1))
            f = 0.0 if seg_cost[i] <= 0 else (c - cum[i]) / seg_cost[i]
            f = float(np.clip(f, 0.0, 1.0))
            return nodes[i] + f * (nodes[i + 1] - nodes[i]), _slerp(quats[i], quats[i + 1], f)

        # Dense IK along each segment, seeded and pulled towards the joint-space
        # interpolation between the waypoints' postures (continuity).
        n_dense = max(2, int(math.ceil(max(length / self.path_step, float(seg_ang.sum()) / PATH_ANGLE_STEP))) + 1)
        us = np.linspace(0.0, 1.0, n_dense)
        qs = [q0]
        q = q0
        for u in us[1:]:
            pos, quat = pose_at(float(u))
            c = u * total
            i = int(np.clip(np.searchsorted(cum, c, side="right") - 1, 0, len(seg_cost) - 1))
            f = 0.0 if seg_cost[i] <= 0 else float(np.clip((c - cum[i]) / seg_cost[i], 0.0, 1.0))
            guide = goals[i] + f * (goals[i + 1] - goals[i])
            sol = None
            if approach in FRONT_APPROACHES:
                # Continue the posture along the line: the level hand's IK has several
                # families, and the waypoints' postures may lie in different ones.
                sol = self._solve_ik(pos, quat, q, rest=q)
            if sol is None:
                sol = self._solve_ik(pos, quat, 0.5 * (q + guide), guide)
            if sol is None:
                sol = self._solve_ik(pos, quat, q)
            if sol is None:
                raise PrimitiveFailure(
                    FailureReason.UNREACHABLE,
                    f"no IK solution at ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f})",
                )
            if np.max(np.abs(sol - q)) > MAX_JOINT_JUMP:
                raise PrimitiveFailure(
                    FailureReason.UNREACHABLE,
                    f"no continuous IK path near ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f})",
                )
            if self.collides(sol):
                raise PrimitiveFailure(
                    FailureReason.UNREACHABLE,
                    f"the arm would hit a known obstacle (the shelf) reaching "
                    f"({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f})",
                )
            qs.append(sol)
            q = sol
        dense = np.array(qs)
        # Time-parametrise with a smooth start and stop; stretch if a joint would be too fast.
        duration = max(total, CONTROL_DT)
        for _ in range(4):
            n_ticks = max(1, int(math.ceil(duration / CONTROL_DT - 1e-9)))
            u_tick = _smoothstep(np.arange(n_ticks + 1) / n_ticks)
            traj = np.stack([np.interp(u_tick, us, dense[:, j]) for j in range(7)], axis=1)
            rate = np.max(np.abs(np.diff(traj, axis=0)) / CONTROL_DT / ARM_MAX_VELOCITY)
            if rate <= JOINT_SPEED_FRACTION:
                return traj
            duration *= rate / JOINT_SPEED_FRACTION * TIMING_STRETCH
        return traj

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

    def check_lines(self, start: Point, segments: Sequence[tuple[Sequence[Point], float]],
                    approach: str = "down", speed: float = DEFAULT_SPEED) -> None:
        """Plan, without moving, a chain of straight-line motions that begins with the hand
        at ``start`` (reached in joint space): each segment ``(waypoints, yaw)`` from where
        the previous one ends, as :meth:`move_through` would plan it. Raises UNREACHABLE
        naming the first motion that cannot be followed; the world is left unchanged."""
        q = self.solve_ik(start, segments[0][1] if segments else 0.0, approach=approach)
        if q is None:
            p0 = np.asarray(start, dtype=float)
            raise PrimitiveFailure(FailureReason.UNREACHABLE,
                                   f"no IK solution at ({p0[0]:.3f}, {p0[1]:.3f}, {p0[2]:.3f})")
        for waypoints, yaw in segments:
            try:
                traj = self.plan_path(waypoints, yaw, speed, approach, start=q)
            except PrimitiveFailure as failure:
                if approach not in FRONT_APPROACHES or failure.reason != FailureReason.UNREACHABLE:
                    raise
                traj = self._plan_from_the_end(waypoints, yaw, speed, failure, start=q,
                                               approach=approach)
            q = traj[-1]

    def _plan_from_the_end(self, waypoints: Sequence[Point], yaw: float | Point, speed: float,
                           failure: PrimitiveFailure, start: Point | None = None,
                           approach: str = "front") -> np.ndarray:
        """A reconfiguration then the front-hand line (see move_through), else ``failure``."""
        q_now = self.joint_positions() if start is None else np.asarray(start, dtype=float)
        here, here_quat = self._shadow_fk(q_now)
        pts = [np.asarray(w, dtype=float) for w in waypoints]
        yaws = ([float(yaw)] * len(pts) if np.ndim(yaw) == 0  # type: ignore[arg-type]
                else [float(v) for v in np.atleast_1d(yaw)])
        end = self.solve_ik(pts[-1], yaws[-1], approach=approach)
        if end is None:
            raise failure
        hand_now = self._yaw_of(here_quat, approach)
        back = [*pts[:-1][::-1], here]
        back_yaws = [*yaws[:-1][::-1], hand_now]
        try:
            reverse = self.plan_path(back, back_yaws, speed, approach, start=end)
        except PrimitiveFailure:
            raise failure from None
        q_start = reverse[-1]
        span = np.abs(q_start - q_now) / (ARM_MAX_VELOCITY * REPOSTURE_SPEED)
        n = max(2, int(math.ceil(SMOOTHSTEP_PEAK * float(span.max()) / CONTROL_DT)))
        blend = q_now[None, :] + _smoothstep(np.arange(n + 1) / n)[:, None] * (q_start - q_now)
        for q in blend[:: max(1, n // 10)]:
            if float(np.linalg.norm(self._shadow_fk(q)[0] - here)) > REPOSTURE_DRIFT or (
                    self.collides(q)):
                raise failure
        try:
            line = self.plan_path(waypoints, yaw, speed, approach, start=q_start)
        except PrimitiveFailure:
            raise failure from None
        return np.vstack([blend, line[1:]])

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
        u = _smoothstep(np.arange(n_ticks + 1) / n_ticks)
        traj = q0[None, :] + u[:, None] * (q1 - q0)[None, :]
        goal, _ = self.forward_kinematics(q1)
        yield from self._follow(traj, goal)

    def transit_to(self, pos: Point, yaw: float = 0.0,
                   speed_scale: float = 0.5, approach: str = "down") -> Iterator[None]:
        """Joint-space motion to a hand pose (the hand's path is not straight: use it
        high above the table or clear of the shelf, e.g. between home, pre-grasp poses
        and bins)."""
        target = np.asarray(pos, dtype=float)
        self._check_target(target)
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
