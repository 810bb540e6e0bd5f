"""``tabletop.spread``: push the most connected brick of a cluttered region apart.

Thesis 2.5.2 ("Spread"): in a cluttered region, find the brick B in contact
with most others (``Brick.neighbours``); place the closed fingers on B and
move it once along X, then once along Y. Each direction is the one in which
the region's point cloud extends less from B (:mod:`primitives.directions`,
Fig. 2.10a), so a small motion takes B (and whatever it drags) away from the
others and out of the region. Large regions (more than ``max_bricks``) are
split into four quadrants and each quadrant is spread.

Contact (param ``contact``): ``"top"`` (default) is the thesis' "places its
fingers on the center of B": the fingertips press ``press_depth`` into B's
top face and drag it; it works however tightly B is surrounded. ``"side"``
lowers the fingers beside B to mid-height and pushes it, which needs free
table behind B.

The Y push starts where the X push left B (predicted: B moved with the
fingers); the belief is not updated in between (the thesis does not analyse
the outcome of a spread either). Ends at home. Outcome::

    {"region": 2, "pushes": [{"brick": 5, "axis": "x", "sign": -1}, ...]}
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from bt_clutter.beliefs.table import Brick, RegionState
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
    most_neighbours,
    require_belief,
    require_reachable,
    target_region,
    top_center,
    travel_z,
)
from bt_clutter.primitives.choices import SpreadChoice, TumbleChoice
from bt_clutter.primitives.directions import (
    away_from_edge,
    keep_inside,
    quadrant_masks,
    spread_directions,
    unit,
)
from bt_clutter.registry import register_primitive

# A side push: fingertips this high above the table (m), starting this far behind the
# contact with B's rear face.
SIDE_PUSH_TIP_HEIGHT = 0.003
SIDE_PUSH_RUN_UP = 0.01


def push_geometry(center_xy: np.ndarray, top_z: float, table_z: float, axis: str, sign: int,
                  distance: float, contact: str, press_depth: float,
                  half_extent: float) -> tuple[np.ndarray, np.ndarray]:
    """Start and end grasp-target positions of one push of a brick centred at ``center_xy``."""
    d = unit(axis, sign)
    c = np.asarray(center_xy, dtype=float)[:2]
    if contact == "top":
        z = top_z + PANDA_HAND.fingertip_below_target - press_depth
        start, end = c, c + d * distance
    else:  # side: fingertips 3 mm above the table, pad against B's rear face
        z = max(table_z + SIDE_PUSH_TIP_HEIGHT + PANDA_HAND.fingertip_below_target,
                top_z - BRICK_HEIGHT / 2)
        back = half_extent + PANDA_HAND.pusher_half
        start = c - d * (back + SIDE_PUSH_RUN_UP)
        end = c + d * (distance - back)
    return np.array([start[0], start[1], z]), np.array([end[0], end[1], z])


def _half_extent(brick: Brick, axis: str) -> float:
    pts = np.asarray(brick.points, dtype=float)
    if len(pts) == 0:
        return float(np.max(brick.extent[:2])) / 2
    a = 0 if axis == "x" else 1
    return float(pts[:, a].max() - pts[:, a].min()) / 2


@dataclass(frozen=True)
class SpreadParams:
    """Parameters of ``tabletop.spread``."""

    push_distance: float = param(0.05, doc="how far B is moved along each axis", unit="m")
    # Half the tumble's margin: measured over 5 scenes x 3 densities, 0.025 m
    # needed fewer spreads than 0.05 m and lost no more bricks than 0 m.
    front_margin: float = param(PUSH_FRONT_MARGIN / 2, doc="room kept ahead of a push inside "
                                "the work area, for bricks driven along with B", unit="m")
    max_bricks: int = param(6, doc="regions with more bricks are spread quadrant by quadrant")
    band: float | None = param(None, doc="only points within this distance across the push axis "
                               "count for the extents (null: the whole region, thesis Fig. "
                               "2.10a)", unit="m")
    contact: Literal["top", "side"] = param(
        "top", doc="'top': press on B's top and drag; 'side': push its side")
    press_depth: float = param(0.002, doc="how far the fingertips press into B's top", unit="m")
    push_speed: float = param(0.05, doc="speed while pushing", unit="m/s")
    speed: float = param(0.25, doc="speed of the other motions", unit="m/s")
    clearance: float = param(0.04, doc="height above the region's top for moves between pushes",
                             unit="m")
    return_home: bool = param(True, doc="go home (out of the camera's view) at the end")


@dataclass(frozen=True)
class SpreadPush:
    """One push of a spread: brick B along ``axis`` (``sign``), grasp-target start and end."""

    brick: int
    axis: str
    sign: int
    start: np.ndarray  # (3,)
    end: np.ndarray  # (3,)
    yaw: float


@dataclass(kw_only=True)
class SpreadPlan(Plan):
    """The pushes of a spread, in order, and the height the hand travels at between them."""

    region: int
    pushes: list[SpreadPush]
    safe_z: float
    params: SpreadParams

    def reach_poses(self) -> list[tuple[tuple[float, float, float], float]]:
        """Every hand pose of the spread (position, yaw), each push's start and end at its
        own height and at ``safe_z``: what must have an IK solution before moving."""
        return [((pos[0], pos[1], z), push.yaw) for push in self.pushes
                for pos in (push.start, push.end) for z in (pos[2], self.safe_z)]

    def model_pushes(self, fingertip_below_target: float) -> list[Push]:
        """The pushes for the push model (fingertip paths; B carried along)."""
        return [Push(np.asarray(p.start, float)[:2], np.asarray(p.end, float)[:2],
                     z=float(p.start[2]) - fingertip_below_target, carry=p.brick)
                for p in self.pushes]


@register_primitive("tabletop.spread", params=SpreadParams, aliases=("panda.spread",))
class Spread(ArmPrimitive):
    """Push the brick with most neighbours along X, then Y, out of its cluttered region."""
    targets = ("perturbation", "region", "brick", "object", "none")

    def plan(self, belief: Any, target: Any, params: SpreadParams) -> SpreadPlan:
        if isinstance(target, SpreadChoice):
            return self._plan_choice(require_belief(belief), target, params)
        if isinstance(target, TumbleChoice):  # the fallback of a tumble: spread its region
            target = target.region
        belief, region, bricks, points = target_region(
            belief, target, (RegionState.CLUTTERED, RegionState.PILED))
        groups: list[tuple[list[Brick], np.ndarray]] = []
        if len(bricks) > params.max_bricks and len(points):
            center = (points[:, :2].min(0) + points[:, :2].max(0)) / 2
            masks = quadrant_masks(points, center)
            cents = np.array([np.asarray(b.centroid)[:2] for b in bricks])
            bmasks = quadrant_masks(np.c_[cents, np.zeros(len(cents))], center)
            for m, bm in zip(masks, bmasks, strict=True):
                members = [b for b, inside in zip(bricks, bm, strict=True) if inside]
                if members and m.any():
                    groups.append((members, points[m]))
        else:
            groups.append((bricks, points))
        table_z = float(belief.table_z)
        safe_z = travel_z(points, [float(b.top_z) for b in bricks], table_z, params.clearance)
        pushes = []
        for members, pts in groups:
            sub_center = (pts[:, :2].min(0) + pts[:, :2].max(0)) / 2
            b = most_neighbours(members, sub_center)
            c = top_center(b)
            sx, sy = spread_directions(pts, c, params.band)
            pos = c
            for axis, sign in (("x", sx), ("y", sy)):
                sign = keep_inside(pos, axis, sign, params.push_distance,
                                   WORK_AREA_MIN, WORK_AREA_MAX,
                                   margin=params.front_margin, radius=PUSH_RADIUS)
                sign = away_from_edge(points, axis, sign, WORK_AREA_MIN, WORK_AREA_MAX,
                                      params.front_margin)
                pushes.append(_push(b, pos, axis, sign, table_z, params))
                pos = pos + unit(axis, sign) * params.push_distance
        return SpreadPlan("tabletop.spread", region, region=region.id, pushes=pushes,
                          safe_z=safe_z, params=params)

    def _plan_choice(self, belief: Any, choice: SpreadChoice, params: SpreadParams) -> SpreadPlan:
        """Exactly the pushes a planner chose (``choose_perturbation``)."""
        try:
            b = belief.brick(choice.brick)
        except StopIteration:
            raise PrimitiveFailure(FailureReason.NO_TARGET,
                                   f"no brick {choice.brick} in the belief") from None
        region = choice.region
        points = np.asarray(region.points, dtype=float).reshape(-1, 3)
        table_z = float(belief.table_z)
        safe_z = travel_z(points, [float(b.top_z)], table_z, params.clearance)
        pos = top_center(b)
        pushes = []
        for axis, sign in choice.pushes:
            pushes.append(_push(b, pos, axis, sign, table_z, params))
            pos = pos + unit(axis, sign) * params.push_distance
        return SpreadPlan("tabletop.spread", region, region=region.id, pushes=pushes,
                          safe_z=safe_z, params=params)

    def execute(self, robot: ArmRobot, plan: SpreadPlan) -> Execution:
        require_reachable(robot, [
            (f"push of brick {push.brick} along {push.axis}:", (pos[0], pos[1], z), push.yaw)
            for push in plan.pushes for pos in (push.start, push.end)
            for z in (pos[2], plan.safe_z)])
        yield from guarded(robot, self._pushes(robot, plan), plan.params.return_home)
        return {"region": plan.region,
                "pushes": [{"brick": p.brick, "axis": p.axis, "sign": p.sign}
                           for p in plan.pushes]}

    @staticmethod
    def _pushes(robot: ArmRobot, plan: SpreadPlan) -> Iterator[None]:
        o, safe_z = plan.params, plan.safe_z
        first = plan.pushes[0]
        above = np.array([first.start[0], first.start[1], safe_z])
        yield from robot.transit_to(above, first.yaw)
        yield from robot.close_gripper(grasp=False)
        for push in plan.pushes:
            s, e, yaw = push.start, push.end, push.yaw
            yield from robot.move_to((s[0], s[1], safe_z), yaw, speed=o.speed)
            yield from robot.move_to(s, yaw, speed=o.push_speed * 2)
            yield from robot.move_to(e, yaw, speed=o.push_speed)
            yield from robot.move_to((e[0], e[1], safe_z), yaw, speed=o.push_speed * 2)


def _push(b: Brick, pos: np.ndarray, axis: str, sign: int, table_z: float,
          params: SpreadParams) -> SpreadPush:
    """The push of brick ``b`` (its top face now at ``pos``) along ``axis`` by ``sign``."""
    start, end = push_geometry(pos, float(b.top_z), table_z, axis, sign, params.push_distance,
                               params.contact, params.press_depth, _half_extent(b, axis))
    return SpreadPush(b.id, axis, sign, start, end, 0.0 if axis == "x" else np.pi / 2)
