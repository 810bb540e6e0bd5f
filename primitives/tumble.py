"""``tabletop.tumble``: sweep the hand through the top of a pile to topple it.

Thesis 2.5.2 ("Tumble"): in a piled-up region, locate the centroid p of the
topmost object; the hand moves through three waypoints along X -- before p,
p, and beyond p -- in the direction in which the point cloud around p
extends less (:func:`primitives.directions.tumble_direction`, Fig. 2.10b),
because the pile falls more easily that way. The sweep starts at the nearest
point behind p where the cloud leaves room to lower the fingers. The sweep runs with closed
fingers just above the bricks lying on the table (``clearance``), so it
strikes everything piled on them along the line -- the top brick included
-- low, and slides it off rather than flipping it onto its side.

``axis`` (``"x"``, default, or ``"y"``) chooses the sweep axis. When a
waypoint has no IK solution the primitive fails with ``UNREACHABLE`` before
the robot moves; the tree then tries ``axis: y``, then spread (that fallback
is tree structure, thesis 2.5.2). Ends at home. Outcome::

    {"region": 1, "brick": 4, "axis": "x", "sign": 1}
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from bt_clutter.beliefs.table import RegionState
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.duplo import BRICK_HEIGHT
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.domain.tabletop import PUSH_FRONT_MARGIN, PUSH_RADIUS, WORK_AREA_MAX, WORK_AREA_MIN
from bt_clutter.geometry.push_model import Push
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import (
    ArmPrimitive,
    guarded,
    require_reachable,
    target_region,
    top_center,
    travel_z,
)
from bt_clutter.primitives.choices import TumbleChoice
from bt_clutter.primitives.directions import (
    away_from_edge,
    extents_along,
    keep_inside,
    path_blocked,
    tumble_direction,
    unit,
)
from bt_clutter.registry import register_primitive

# Half width of the strip a sweep clears: a brick's half length plus the fingers.
CORRIDOR_HALF_WIDTH = 0.03


# The fingertips sweep at least this far (m) below the top brick's top, so they strike it.
STRIKE_DEPTH = 0.004
# Cloud points within this height (m) below the fingertips still block their descent;
# points within this distance (m) beyond the pusher's half thickness block a start.
DESCENT_SLACK = 0.002
START_CLEARANCE = 0.004


def clear_start(points: np.ndarray, p: np.ndarray, d: np.ndarray, tip: float, max_back: float,
                step: float = 0.005, across: float = 0.03) -> np.ndarray:
    """The nearest point behind ``p`` (against ``d``) where the closed fingers can come down to
    fingertip height ``tip`` without landing on the cloud; at most ``max_back`` behind."""
    pts = np.asarray(points, dtype=float)
    perp = np.array([-d[1], d[0]])
    high = pts[pts[:, 2] > tip - DESCENT_SLACK] if len(pts) else pts
    first = BRICK_HEIGHT / 2 + PANDA_HAND.pusher_half
    for s in np.arange(first, max_back, step):
        c = p - d * s
        if len(high) == 0:
            return c
        rel = high[:, :2] - c
        blocked = ((np.abs(rel @ d) <= PANDA_HAND.pusher_half + START_CLEARANCE)
                   & (np.abs(rel @ perp) <= across))
        if not blocked.any():
            return c
    return p - d * max_back


@dataclass(frozen=True)
class TumbleParams:
    """Parameters of ``tabletop.tumble``."""

    axis: Literal["x", "y"] = param("x", doc="sweep axis")
    band: float | None = param(None, doc="only points within this distance across the axis "
                               "count for the extents (null: the whole region)", unit="m")
    sweep_height: float | None = param(None, doc="fingertip height above the table during the "
                                       "sweep; null: `clearance` above the bricks lying on the "
                                       "table", unit="m")
    clearance: float = param(0.004, doc="fingertips this far above the first layer of bricks",
                             unit="m")
    margin: float = param(0.01, doc="start this far outside the region's cloud", unit="m")
    overshoot: float = param(0.04, doc="end this far beyond the region's cloud", unit="m")
    max_ahead: float = param(0.08, doc="but sweep at most this far past p plus the overshoot",
                             unit="m")
    avoid_regions: bool = param(True, doc="turn a sweep around that would run into another "
                                "region")
    min_pile_height: float = param(0.035, doc="refuse (NO_TARGET) when the topmost brick's top "
                                   "is lower than this above the table: nothing lies on "
                                   "anything, the region is only taller than one layer because "
                                   "of bricks on their side", unit="m")
    sweep_speed: float = param(0.05, doc="speed of the sweep; slow, so that struck bricks do not "
                               "slide far beyond its end", unit="m/s")
    speed: float = param(0.25, doc="speed of the other motions", unit="m/s")
    height: float = param(0.04, doc="height above the pile's top for the approach", unit="m")
    return_home: bool = param(True, doc="go home (out of the camera's view) at the end")


@dataclass(kw_only=True)
class TumblePlan(Plan):
    """A sweep through the top of a pile: its waypoints (grasp targets) at one height."""

    region: int
    brick: int  # the topmost brick, struck
    axis: str
    sign: int
    waypoints: list[np.ndarray]  # (3,) each: before p, p, beyond p
    safe_z: float
    yaw: float
    params: TumbleParams

    def reach_poses(self) -> list[tuple[tuple[float, float, float], float]]:
        """Every hand pose of the sweep (position, yaw), in the order it is driven: above
        the first waypoint, the waypoints, above the last."""
        first, last = self.waypoints[0], self.waypoints[-1]
        checks: list[Any] = [(first[0], first[1], self.safe_z), *self.waypoints,
                             (last[0], last[1], self.safe_z)]
        return [((float(q[0]), float(q[1]), float(q[2])), self.yaw) for q in checks]

    def model_pushes(self, fingertip_below_target: float) -> list[Push]:
        """The sweep's segments for the push model (fingertip paths)."""
        wps = [np.asarray(w, float) for w in self.waypoints]
        return [Push(a[:2], b[:2], z=float(a[2]) - fingertip_below_target)
                for a, b in zip(wps[:-1], wps[1:], strict=True)]


@register_primitive("tabletop.tumble", params=TumbleParams, aliases=("panda.tumble",))
class Tumble(ArmPrimitive):
    """Sweep through the topmost brick of a pile along X (or Y) to topple the pile."""
    targets = ("perturbation", "region", "brick", "object", "none")

    def plan(self, belief: Any, target: Any, params: TumbleParams) -> TumblePlan:
        o = params
        choice = target if isinstance(target, TumbleChoice) else None
        belief, region, bricks, points = target_region(
            belief, choice.region if choice else target, (RegionState.PILED,))
        axis = choice.axis if choice else o.axis
        if axis not in ("x", "y"):
            raise PrimitiveFailure(FailureReason.ERROR, f"axis must be 'x' or 'y', not {axis!r}")
        top = max(bricks, key=lambda b: (float(b.top_z), -b.id))
        # Deviation (measured at 857 bricks/m²): perception calls a region piled when its
        # cloud rises above 1.5 layers, which bricks lying on their side (31.8 mm) do
        # alone. A sweep slides such bricks instead of toppling them, round after round;
        # failing here sends the tree's "tumble X, else Y, else spread" to the spread.
        if float(top.top_z) - float(belief.table_z) < o.min_pile_height:
            raise PrimitiveFailure(
                FailureReason.NO_TARGET,
                f"region {region.id}: top at {1000 * (float(top.top_z) - float(belief.table_z)):.1f} mm "
                "is no pile (bricks on their side); spread it")
        p = top_center(top)
        sign = choice.sign if choice else tumble_direction(points, p, axis, o.band)
        neg, pos = extents_along(points, p, axis, o.band)
        ahead_of = {1: pos, -1: neg}
        # The guard checks where the sweep ends (fingers' front, as ``beyond`` below)
        # plus what the sweep drives ahead of it, against the box and the radial reach.
        reach = min(ahead_of[sign], o.max_ahead) + PANDA_HAND.pusher_half + o.overshoot
        if not choice:  # a chosen sweep was judged with its outcome already
            sign = keep_inside(p, axis, sign, reach, WORK_AREA_MIN, WORK_AREA_MAX,
                               margin=PUSH_FRONT_MARGIN, radius=PUSH_RADIUS)
            sign = away_from_edge(points, axis, sign, WORK_AREA_MIN, WORK_AREA_MAX,
                                  PUSH_FRONT_MARGIN)
        # Deviation from the thesis' rule (which looks at this region only): a sweep
        # that would drive the struck brick into another region merges the two (and a
        # small region next to a big one is then swept back and forth, round after
        # round); turn it around when the other way is free and stays in reach.
        others = [np.asarray(r.points, dtype=float).reshape(-1, 3) for r in belief.regions
                  if r.id != region.id and len(r.points)]
        if others and o.avoid_regions and not choice:
            other_pts = np.concatenate(others)
            length = reach + PUSH_FRONT_MARGIN
            if path_blocked(other_pts, p, axis, sign, length, CORRIDOR_HALF_WIDTH):
                back = min(ahead_of[-sign], o.max_ahead) + PANDA_HAND.pusher_half + o.overshoot
                if (not path_blocked(other_pts, p, axis, -sign, back + PUSH_FRONT_MARGIN,
                                     CORRIDOR_HALF_WIDTH)
                        and keep_inside(p, axis, -sign, back, WORK_AREA_MIN, WORK_AREA_MAX,
                                        margin=PUSH_FRONT_MARGIN, radius=PUSH_RADIUS) == -sign):
                    sign = -sign
        behind, ahead = (neg, pos) if sign > 0 else (pos, neg)
        d = unit(axis, sign)
        table_z = float(belief.table_z)
        if o.sweep_height is not None:
            tip = table_z + o.sweep_height
        else:
            tip = table_z + BRICK_HEIGHT + o.clearance
        tip = min(tip, float(top.top_z) - STRIKE_DEPTH)
        z = tip + PANDA_HAND.fingertip_below_target
        before = clear_start(points, p, d, tip, behind + PANDA_HAND.pusher_half + o.margin)
        beyond = p + d * (min(ahead, o.max_ahead) + PANDA_HAND.pusher_half + o.overshoot)
        waypoints = [np.array([q[0], q[1], z]) for q in (before, p, beyond)]
        safe_z = travel_z(points, [float(top.top_z)], table_z, o.height)
        yaw = 0.0 if axis == "x" else np.pi / 2
        return TumblePlan("tabletop.tumble", region, region=region.id, brick=top.id, axis=axis,
                          sign=sign, waypoints=waypoints, safe_z=safe_z, yaw=yaw, params=params)

    def execute(self, robot: ArmRobot, plan: TumblePlan) -> Execution:
        checks = [pos for pos, _ in plan.reach_poses()]
        require_reachable(robot, [(f"tumble along {plan.axis}:", pos, plan.yaw)
                                  for pos in checks])
        yield from guarded(robot, self._sweep(robot, plan), plan.params.return_home)
        return {"region": plan.region, "brick": plan.brick, "axis": plan.axis,
                "sign": plan.sign}

    @staticmethod
    def _sweep(robot: ArmRobot, plan: TumblePlan) -> Iterator[None]:
        wps, yaw, speed, z = plan.waypoints, plan.yaw, plan.params.sweep_speed, plan.safe_z
        yield from robot.transit_to((wps[0][0], wps[0][1], z), yaw)
        yield from robot.close_gripper(grasp=False)
        yield from robot.move_to(wps[0], yaw, speed=speed)
        yield from robot.move_through(wps[1:], yaw, speed=speed)
        yield from robot.move_to((wps[-1][0], wps[-1][1], z), yaw, speed=speed)
