"""``panda.tumble``: sweep the hand through the top of a pile to topple it.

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
from typing import Any, ClassVar

import numpy as np

from bt_clutter.beliefs.table import RegionState
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.duplo import BRICK_HEIGHT
from bt_clutter.domain.gripper import PANDA_HAND
from bt_clutter.domain.tabletop import PUSH_FRONT_MARGIN, PUSH_RADIUS, WORK_AREA_MAX, WORK_AREA_MIN
from bt_clutter.params import Param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import (
    MIN_TRAVEL_HEIGHT,
    ArmPrimitive,
    guarded,
    options,
    require_belief,
    require_reachable,
    resolve_region,
    top_center,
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


@register_primitive("panda.tumble")
class Tumble(ArmPrimitive):
    """Sweep through the topmost brick of a pile along X (or Y) to topple the pile."""

    params: ClassVar[dict[str, Param]] = {
        "axis": Param(str, "x", "sweep axis", choices=("x", "y")),
        "band": Param(float, None, "only points within this distance across the axis count for "
                                   "the extents (null: the whole region)"),
        "sweep_height": Param(float, None, "fingertip height above the table during the sweep (m); "
                                           "null: `clearance` above the bricks lying on the table"),
        "clearance": Param(float, 0.004, "fingertips this far above the first layer of bricks (m)"),
        "margin": Param(float, 0.01, "start this far outside the region's cloud (m)"),
        "overshoot": Param(float, 0.04, "end this far beyond the region's cloud (m)"),
        "max_ahead": Param(float, 0.08, "but sweep at most this far past p plus the overshoot (m)"),
        "avoid_regions": Param(bool, True, "turn a sweep around that would run into another region"),
        "min_pile_height": Param(float, 0.035, "refuse (NO_TARGET) when the topmost brick's top is "
                                                "lower than this above the table: nothing lies on "
                                                "anything, the region is only taller than one layer "
                                                "because of bricks on their side (m)"),
        "sweep_speed": Param(float, 0.05, "speed of the sweep (m/s); slow, so that struck bricks "
                                                 "do not slide far beyond its end"),
        "speed": Param(float, 0.25, "speed of the other motions (m/s)"),
        "height": Param(float, 0.04, "height above the pile's top for the approach (m)"),
        "return_home": Param(bool, True, "go home (out of the camera's view) at the end"),
    }

    def plan(self, belief: Any, target: Any = None, **params: Any) -> Plan:
        opts = options(self.params, params)
        belief = require_belief(belief)
        choice = target if isinstance(target, TumbleChoice) else None
        region = choice.region if choice else resolve_region(belief, target, (RegionState.PILED,))
        bricks = belief.bricks_in(region)
        if not bricks:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"region {region.id} holds no brick")
        axis = choice.axis if choice else opts["axis"]
        if axis not in ("x", "y"):
            raise PrimitiveFailure(FailureReason.ERROR, f"axis must be 'x' or 'y', not {axis!r}")
        top = max(bricks, key=lambda b: (float(b.top_z), -b.id))
        # Deviation (measured at 857 bricks/m²): perception calls a region piled when its
        # cloud rises above 1.5 layers, which bricks lying on their side (31.8 mm) do
        # alone. A sweep slides such bricks instead of toppling them, round after round;
        # failing here sends the tree's "tumble X, else Y, else spread" to the spread.
        if float(top.top_z) - float(belief.table_z) < float(opts["min_pile_height"]):
            raise PrimitiveFailure(
                FailureReason.NO_TARGET,
                f"region {region.id}: top at {1000 * (float(top.top_z) - float(belief.table_z)):.1f} mm "
                "is no pile (bricks on their side); spread it")
        p = top_center(top)
        points = np.asarray(region.points, dtype=float)
        if len(points) == 0:
            points = np.concatenate([np.asarray(b.points, dtype=float).reshape(-1, 3) for b in bricks])
        sign = choice.sign if choice else tumble_direction(points, p, axis, opts["band"])
        neg, pos = extents_along(points, p, axis, opts["band"])
        ahead_of = {1: pos, -1: neg}
        # The guard checks where the sweep ends (fingers' front, as ``beyond`` below)
        # plus what the sweep drives ahead of it, against the box and the radial reach.
        reach = min(ahead_of[sign], float(opts["max_ahead"])) + PANDA_HAND.pusher_half + float(opts["overshoot"])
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
        if others and opts["avoid_regions"] and not choice:
            other_pts = np.concatenate(others)
            length = reach + PUSH_FRONT_MARGIN
            if path_blocked(other_pts, p, axis, sign, length, CORRIDOR_HALF_WIDTH):
                back = min(ahead_of[-sign], float(opts["max_ahead"])) + PANDA_HAND.pusher_half + float(opts["overshoot"])
                if (not path_blocked(other_pts, p, axis, -sign, back + PUSH_FRONT_MARGIN,
                                     CORRIDOR_HALF_WIDTH)
                        and keep_inside(p, axis, -sign, back, WORK_AREA_MIN, WORK_AREA_MAX,
                                        margin=PUSH_FRONT_MARGIN, radius=PUSH_RADIUS) == -sign):
                    sign = -sign
        behind, ahead = (neg, pos) if sign > 0 else (pos, neg)
        d = unit(axis, sign)
        table_z = float(belief.table_z)
        if opts["sweep_height"] is not None:
            tip = table_z + float(opts["sweep_height"])
        else:
            tip = table_z + BRICK_HEIGHT + float(opts["clearance"])
        tip = min(tip, float(top.top_z) - STRIKE_DEPTH)
        z = tip + PANDA_HAND.fingertip_below_target
        before = clear_start(points, p, d, tip, behind + PANDA_HAND.pusher_half + float(opts["margin"]))
        beyond = p + d * (min(ahead, float(opts["max_ahead"])) + PANDA_HAND.pusher_half + float(opts["overshoot"]))
        waypoints = [np.array([q[0], q[1], z]) for q in (before, p, beyond)]
        pile_top = max(float(np.max(points[:, 2])), float(top.top_z))
        safe_z = max(pile_top + float(opts["height"]), table_z + MIN_TRAVEL_HEIGHT)
        yaw = 0.0 if axis == "x" else np.pi / 2
        return Plan("panda.tumble", region, {
            "region": region.id, "brick": top.id, "axis": axis, "sign": sign,
            "waypoints": waypoints, "safe_z": safe_z, "yaw": yaw,
            **{k: opts[k] for k in ("sweep_speed", "speed", "return_home")},
        })

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        d = plan.data
        wps, yaw, safe_z = d["waypoints"], d["yaw"], d["safe_z"]
        first, last = wps[0], wps[-1]
        checks = [(first[0], first[1], safe_z), *wps, (last[0], last[1], safe_z)]
        require_reachable(robot, [(f"tumble along {d['axis']}:", pos, yaw) for pos in checks])
        yield from guarded(robot, self._sweep(robot, d, checks), d["return_home"])
        return {"region": d["region"], "brick": d["brick"], "axis": d["axis"], "sign": d["sign"]}

    @staticmethod
    def _sweep(robot: ArmRobot, d: dict[str, Any], checks: list[Any]) -> Iterator[None]:
        wps, yaw = d["waypoints"], d["yaw"]
        yield from robot.transit_to(checks[0], yaw)
        yield from robot.close_gripper(grasp=False)
        yield from robot.move_to(wps[0], yaw, speed=d["sweep_speed"])
        yield from robot.move_through(wps[1:], yaw, speed=d["sweep_speed"])
        yield from robot.move_to(checks[-1], yaw, speed=d["sweep_speed"])
