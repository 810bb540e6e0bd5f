"""The Panda's kinematics: inverse kinematics on a private copy of the arm, hand frames, seeds.

:class:`PandaKinematics` is the part of :class:`bt_clutter.sim.panda.PandaRobot`
that answers questions about postures without moving the world. On a private
DIRECT client holding a copy of the arm (and the static boxes the robot knows
a priori) it gives forward kinematics, IK for a hand pose seeded per approach
(``down``, ``front``, ``front_pitched``: the hand orientations of
:func:`hand_quaternion`), and whether a posture comes within
:data:`OBSTACLE_MARGIN` of an obstacle. The arm's model (joints, limits,
workspace, the control tick :data:`CONTROL_DT`) lives here too; straight-line
motions are planned on top of it (:mod:`bt_clutter.sim.panda_paths`)::

    q = robot.solve_ik((0.45, 0.0, 0.70), approach="front")   # (7,) joint angles, or None
    pos, yaw = robot.forward_kinematics(q)
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pybullet as p

from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.domain.shelf import ANGLED_HANDS
from bt_clutter.domain.tabletop import REACH_RADIUS, TABLE_TOP_Z
from bt_clutter.domain.vectors import Point

# Simulated seconds per control tick: one ``next()`` of a motion generator.
# 0.1 s keeps an 18-brick sorting episode at a few thousand tree ticks.
CONTROL_DT = 0.1
# Joint and link indices of pybullet_data's franka_panda/panda.urdf.
ARM_JOINTS = (0, 1, 2, 3, 4, 5, 6)
FINGER_JOINTS = (9, 10)
EE_LINK = 11  # panda_grasptarget
# Arm joint limits (rad) and velocity limits (rad/s): Franka Emika's published Panda
# limits, as in the URDF (the torque limits drive the motors: sim.panda).
ARM_LOWER = np.array([-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671])
ARM_UPPER = np.array([2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671])
ARM_MAX_VELOCITY = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
FINGER_MAX = PANDA_HAND.finger_travel  # each finger opens 0..4 cm: gripper width 0..8 cm
# Posture the IK null space pulls towards (elbow up, hand down).
REST_Q = np.array([0.0, -0.35, 0.0, -2.45, 0.0, 2.1, math.pi / 4])
# IK seeds for targets far from the base (outstretched) and near it (folded).
EXTENDED_Q = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 1.8, math.pi / 4])
FOLDED_Q = np.array([0.0, 0.25, 0.0, -2.85, 0.0, 3.1, math.pi / 4])
# Cartesian workspace of the grasp target (world frame). Below MIN_Z the fingertips
# would dig into the table.
WORKSPACE_MIN_Z = TABLE_TOP_Z + 0.006  # m
WORKSPACE_MAX_Z = 0.75
WORKSPACE_MIN_RADIUS = 0.22  # horizontal distance from the base axis
# An angled front hand points along the arm, stretched towards an outer column's second
# row (0.78 m out at x 0.73, |y| 0.275): its grasp target may go this far from the base
# axis (m; the Panda reaches 0.855 m to the wrist; IK and the boards decide within it).
ANGLED_REACH_RADIUS = 0.80
IK_TOLERANCE = 0.0015  # m: an IK solution must reach its point this closely
IK_ANGLE_TOLERANCE = 0.02  # rad
# Joint limits as pybullet's IK takes them (seven arm joints, then the two fingers).
_IK_LOWER = [*ARM_LOWER, 0.0, 0.0]
_IK_UPPER = [*ARM_UPPER, FINGER_MAX, FINGER_MAX]
_IK_RANGES = [u - lo for u, lo in zip(_IK_UPPER, _IK_LOWER, strict=True)]
IK_ITERATIONS = 60  # pybullet's damped least squares: iterations per IK round
IK_RESIDUAL = 1e-6  # m: a round stops once this close (seldom: the iteration limit ends most)
PATH_STEP = 0.01  # m between IK samples along a path (continuity check)
# The grasp target may go this far (m) beyond the pickable radius (ends of pushes).
REACH_SLACK = 0.04
# IK scoring: metres of position error one radian of orientation error is worth.
IK_ANGLE_WEIGHT = 0.05
# A jump of any joint larger than this (rad) between path samples breaks continuity.
MAX_JOINT_JUMP = 0.5
TOP_DOWN_ROLL = math.pi
# The angled front hands: pitched as "front_pitched", turned about the vertical towards a
# side wall by their heading (rad, + towards +Y).
HEADINGS = {hand.approach: math.radians(hand.heading_deg) for hand in ANGLED_HANDS}
APPROACHES = ("down", "front", "front_pitched", *HEADINGS)
FRONT_APPROACHES = ("front", "front_pitched", *HEADINGS)
PITCHED_APPROACHES = ("front_pitched", *HEADINGS)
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
# Postures whose links come closer than this (m) to a known obstacle are refused.
OBSTACLE_MARGIN = 0.004
# Variants of the fallback posture, as (joint 2 and joint 4 turned by these fractions of
# the base's turn, plus joint 4 rolled by this many radians).
FRONT_SEED_VARIANTS = ((0.0, 0.0, 0.0), (0.0, -1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 0.9),
                       (0.0, 0.0, -0.9), (-1.0, 0.0, 0.9), (-1.0, 0.0, -0.9))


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
    front hand is pitched down by ``pitch`` (rad) about world Y after turning ``yaw``, an
    angled one then turned by its heading (:data:`HEADINGS`) about world Z."""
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
    heading = HEADINGS.get(approach, 0.0)
    if heading:
        turn = (0.0, 0.0, math.sin(heading / 2.0), math.cos(heading / 2.0))  # about world Z
        _, quat = p.multiplyTransforms((0, 0, 0), turn, (0, 0, 0), quat)
    x, y, z, w = quat
    return x, y, z, w


def angle_between(qa: Point, qb: Point) -> float:
    """Angle (rad) between two orientations given as quaternions."""
    d = abs(float(np.dot(np.asarray(qa), np.asarray(qb))))
    return 2.0 * math.acos(min(1.0, d))


class PandaKinematics:
    """The planning methods of :class:`~bt_clutter.sim.panda.PandaRobot` (see the module
    docstring). The robot's ``__init__`` sets the attributes below (the kinematic copy
    ``_shadow``/``_shadow_body`` with the known ``obstacles``) and the robot senses
    :meth:`joint_positions`, the posture a plan starts from by default."""

    client: int
    body: int
    base_position: np.ndarray
    path_step: float
    ik_iterations: int
    front_pitch: float
    edge_pitch: float
    obstacles: list[tuple[tuple[float, ...], tuple[float, ...]]]
    _shadow: int
    _shadow_body: int
    _obstacle_bodies: list[int]

    def joint_positions(self) -> np.ndarray:
        """Sensed arm joint angles (7,)."""
        raise NotImplementedError

    def _shadow_box(self, half: Sequence[float], center: Sequence[float]) -> int:
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half),
                                     physicsClientId=self._shadow)
        return p.createMultiBody(0.0, col, basePosition=list(center),
                                 physicsClientId=self._shadow)


    # ------------------------------------------------------------------ hand frames

    def _yaw_of(self, quat: Point, approach: str = "down") -> float:
        m = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        heading = HEADINGS.get(approach, 0.0)
        if heading:  # undo the turn about the vertical: the yaw is about the gripper axis
            c, s = math.cos(heading), math.sin(heading)
            m = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ m
        if approach in FRONT_APPROACHES:
            # The fingers' closing axis, turned about the gripper axis from -Y towards the
            # axis' "up" (gripper axis x Y: +Z for a level hand, whatever the pitch).
            up = np.cross(m[:, 2], [0.0, 1.0, 0.0])
            up /= max(float(np.linalg.norm(up)), 1e-9)
            return normalize_yaw(math.atan2(-float(m[:, 1] @ up), -m[1, 1]))
        return normalize_yaw(math.atan2(m[1, 0], m[0, 0]))

    def pitch_at(self, yaw: float, approach: str = "front_pitched") -> float:
        """How far the hand points down at ``yaw``: for ``front_pitched`` (and the angled
        hands), ``front_pitch`` at yaw 0 (a grasp), ``edge_pitch`` turned edge-on (yaw pi/2,
        a push), in between for turns between; 0 for every other approach."""
        if approach not in PITCHED_APPROACHES:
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
            ang = angle_between(got_quat, quat)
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
        if not self.in_workspace(target, approach):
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
                level = angle_between(first_quat, quat) < FRONT_SEED_ANGLE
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

    def in_workspace(self, pos: Point, approach: str = "down") -> bool:
        """Whether a grasp-target position lies in the robot's allowed workspace (for an
        angled front hand out to :data:`ANGLED_REACH_RADIUS`)."""
        x, y, z = (float(v) for v in pos)
        r = math.hypot(x - self.base_position[0], y - self.base_position[1])
        return (WORKSPACE_MIN_Z - 1e-9 <= z <= WORKSPACE_MAX_Z
                and WORKSPACE_MIN_RADIUS <= r <= self.reach_radius(approach))

    @staticmethod
    def reach_radius(approach: str = "down") -> float:
        """How far from the base axis a grasp target of ``approach`` may go (m)."""
        return ANGLED_REACH_RADIUS if approach in HEADINGS else REACH_RADIUS + REACH_SLACK

    def can_reach(self, pos: Point, yaw: float = 0.0, approach: str = "down") -> bool:
        """IK feasibility of a hand pose; the simulation state is left unchanged."""
        return self.solve_ik(pos, yaw, approach=approach) is not None



