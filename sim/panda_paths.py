"""The Panda's straight-line motions, planned on its kinematic copy: joint trajectories per control tick.

:class:`PandaPaths` adds to :class:`~bt_clutter.sim.panda_kinematics.PandaKinematics`
(IK on the private copy of the arm) what the robot needs to move its hand
along straight lines: :meth:`~PandaPaths.plan_path` samples the lines every
``path_step`` metres, solves IK at each sample continuing the previous
posture, refuses jumps and postures near known obstacles, and time-parametrises
the result with a smooth start and stop within the joints' speed limits, one
row per control tick; :meth:`~PandaPaths.check_lines` plans a chain of such
motions without moving; a front-hand line the current posture cannot follow is
planned from its end (:meth:`~PandaPaths._plan_from_the_end`);
:meth:`~PandaPaths.front_reach_x` scans how deep the front hand gets into a
shelf. Nothing here moves the world::

    traj = robot.plan_path([(0.5, 0.0, 0.10)], yaw=0.3)   # (ticks + 1, 7); UNREACHABLE raises
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from bt_clutter.domain.vectors import Point
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.sim.panda_kinematics import (
    ARM_MAX_VELOCITY,
    CONTROL_DT,
    FRONT_APPROACHES,
    HEADINGS,
    MAX_JOINT_JUMP,
    WORKSPACE_MAX_Z,
    WORKSPACE_MIN_RADIUS,
    WORKSPACE_MIN_Z,
    PandaKinematics,
    angle_between,
)

DEFAULT_SPEED = 0.30  # m/s, average along a straight line
ANGULAR_SPEED = 1.5  # rad/s, hand yaw
# Densest IK sampling of a rotation along a path (rad between samples).
PATH_ANGLE_STEP = 0.05
# Trajectories keep every joint below this fraction of its velocity limit, stretching
# the timing by this margin when one would exceed it.
JOINT_SPEED_FRACTION = 0.8
TIMING_STRETCH = 1.05
# A smoothstep profile peaks at 1.5x its average speed: joint motions last this much
# longer than the slowest joint's distance over its allowed speed.
SMOOTHSTEP_PEAK = 1.5
# A front-hand line planned from its end may start with a reconfiguration of the arm
# that moves the hand at most this far (m), at this fraction of the joints' speed limits.
REPOSTURE_DRIFT = 0.05
REPOSTURE_SPEED = 0.3
# front_reach_x: a straight-line scan whose posture runs out this far (m) in from its start
# or more tries planning from the end, for at most this many further steps.
REACH_RETRY_DEPTH = 0.15
REACH_RETRIES = 3


def smoothstep(u: np.ndarray) -> np.ndarray:
    """0 to 1 with zero slope at both ends (``u`` clipped to 0..1): a smooth start and stop."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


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


class PandaPaths(PandaKinematics):
    """Straight-line planning for :class:`~bt_clutter.sim.panda.PandaRobot` (module docstring)."""

    def _check_target(self, pos: np.ndarray, approach: str = "down") -> None:
        if not np.all(np.isfinite(pos)):
            raise PrimitiveFailure(FailureReason.UNREACHABLE, f"non-finite target {pos}")
        if not self.in_workspace(pos, approach):
            r = math.hypot(pos[0] - self.base_position[0], pos[1] - self.base_position[1])
            raise PrimitiveFailure(
                FailureReason.UNREACHABLE,
                f"target ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f}) is outside the workspace "
                f"(z {WORKSPACE_MIN_Z:.3f}..{WORKSPACE_MAX_Z:.2f}, reach "
                f"{WORKSPACE_MIN_RADIUS:.2f}..{self.reach_radius(approach):.2f} m, here {r:.3f} m)",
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
            self._check_target(w, approach)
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
        seg_ang = np.array([angle_between(a, b) for a, b in zip(quats[:-1], quats[1:], strict=True)])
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
            u_tick = smoothstep(np.arange(n_ticks + 1) / n_ticks)
            traj = np.stack([np.interp(u_tick, us, dense[:, j]) for j in range(7)], axis=1)
            rate = np.max(np.abs(np.diff(traj, axis=0)) / CONTROL_DT / ARM_MAX_VELOCITY)
            if rate <= JOINT_SPEED_FRACTION:
                return traj
            duration *= rate / JOINT_SPEED_FRACTION * TIMING_STRETCH
        return traj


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
        blend = q_now[None, :] + smoothstep(np.arange(n + 1) / n)[:, None] * (q_start - q_now)
        for q in blend[:: max(1, n // 10)]:
            if float(np.linalg.norm(self._shadow_fk(q)[0] - here)) > REPOSTURE_DRIFT or (
                    self.collides(q)):
                raise failure
        try:
            line = self.plan_path(waypoints, yaw, speed, approach, start=q_start)
        except PrimitiveFailure:
            raise failure from None
        return np.vstack([blend, line[1:]])


    def front_reach_x(self, ys: Sequence[float] | np.ndarray, xs: Sequence[float] | np.ndarray,
                      zs: Sequence[float],
                      yaw: float = 0.0, approach: str = "front", x_ref: float = 0.0
                      ) -> np.ndarray:
        """Per lateral offset ``y``: the deepest ``x`` among ``xs`` (ascending) the front hand
        at ``yaw`` reaches at every height in ``zs`` along the straight line in from
        ``xs[0]`` (each pose collision-free, continuing the previous posture as
        :meth:`plan_path` does; where that ends, the lines further in planned from their
        end as :meth:`move_through` does), or NaN when not even ``xs[0]``; ``approach``
        is one of :data:`FRONT_APPROACHES`. An angled hand (:data:`HEADINGS`) comes in along
        its heading: ``ys`` are then its lines' lateral offsets at ``x_ref``, the line of
        ``y`` at ``x`` being ``y + tan(heading) (x - x_ref)``. The robot's own reach model
        (IK and its known obstacles); no effect on the world."""
        out = np.full(len(ys), np.nan)
        slope = math.tan(HEADINGS.get(approach, 0.0))
        for i, y_ref in enumerate(ys):

            def line(x: float, y_ref: float = float(y_ref)) -> float:
                return y_ref + slope * (x - x_ref) if slope else y_ref

            deepest = np.inf
            for z in zs:
                start = np.array([xs[0], line(xs[0]), z], dtype=float)
                found = self._solve_pose(start, yaw, None, approach) if self.in_workspace(
                    start, approach) else None
                if found is None:
                    deepest = -np.inf
                    break
                q, quat = found
                q_start, reached = q, xs[0]
                for x in xs[1:]:
                    pos = np.array([x, line(x), z], dtype=float)
                    sol = (self._solve_ik(pos, quat, q, rest=q)
                           if self.in_workspace(pos, approach) else None)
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
                        self._plan_from_the_end([(x, line(x), z)], yaw, DEFAULT_SPEED, stuck,
                                                start=q_start, approach=approach)
                    except PrimitiveFailure:
                        break
                    reached = x
                deepest = min(deepest, reached)
            if np.isfinite(deepest):
                out[i] = deepest
        return out
