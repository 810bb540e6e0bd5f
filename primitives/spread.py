"""``panda.spread``: push the most connected brick of a cluttered region apart.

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
from typing import Any, ClassVar

import numpy as np

from bt_clutter.beliefs.table import Brick, RegionState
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
    most_neighbours,
    options,
    require_belief,
    require_reachable,
    resolve_region,
    top_center,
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


@register_primitive("panda.spread")
class Spread(ArmPrimitive):
    """Push the brick with most neighbours along X, then Y, out of its cluttered region."""

    params: ClassVar[dict[str, Param]] = {
        "push_distance": Param(float, 0.05, "how far B is moved along each axis (m)"),
        # Half the tumble's margin: measured over 5 scenes x 3 densities, 0.025 m
        # needed fewer spreads than 0.05 m and lost no more bricks than 0 m.
        "front_margin": Param(float, PUSH_FRONT_MARGIN / 2, "room kept ahead of a push inside "
                              "the work area, for bricks driven along with B (m)"),
        "max_bricks": Param(int, 6, "regions with more bricks are spread quadrant by quadrant"),
        "band": Param(float, None, "only points within this distance across the push axis count "
                                   "for the extents (null: the whole region, thesis Fig. 2.10a)"),
        "contact": Param(str, "top", "'top': press on B's top and drag; 'side': push its side",
                         choices=("top", "side")),
        "press_depth": Param(float, 0.002, "how far the fingertips press into B's top (m)"),
        "push_speed": Param(float, 0.05, "speed while pushing (m/s)"),
        "speed": Param(float, 0.25, "speed of the other motions (m/s)"),
        "clearance": Param(float, 0.04, "height above the region's top for moves between pushes (m)"),
        "return_home": Param(bool, True, "go home (out of the camera's view) at the end"),
    }

    def plan(self, belief: Any, target: Any = None, **params: Any) -> Plan:
        opts = options(self.params, params)
        belief = require_belief(belief)
        if isinstance(target, SpreadChoice):
            return self._plan_choice(belief, target, opts)
        if isinstance(target, TumbleChoice):  # the fallback of a tumble: spread its region
            target = target.region
        region = resolve_region(belief, target, (RegionState.CLUTTERED, RegionState.PILED))
        bricks = belief.bricks_in(region)
        if not bricks:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"region {region.id} holds no brick")
        points = np.asarray(region.points, dtype=float)
        if len(points) == 0:
            points = np.concatenate([np.asarray(b.points, dtype=float).reshape(-1, 3) for b in bricks])
        groups: list[tuple[list[Brick], np.ndarray]] = []
        if len(bricks) > int(opts["max_bricks"]) and len(points):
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
        top = max(float(np.max(points[:, 2])) if len(points) else table_z,
                  max(float(b.top_z) for b in bricks))
        safe_z = max(top + float(opts["clearance"]), table_z + MIN_TRAVEL_HEIGHT)
        pushes = []
        for members, pts in groups:
            sub_center = (pts[:, :2].min(0) + pts[:, :2].max(0)) / 2
            b = most_neighbours(members, sub_center)
            c = top_center(b)
            sx, sy = spread_directions(pts, c, opts["band"])
            pos = c
            for axis, sign in (("x", sx), ("y", sy)):
                sign = keep_inside(pos, axis, sign, float(opts["push_distance"]),
                                   WORK_AREA_MIN, WORK_AREA_MAX,
                                   margin=float(opts["front_margin"]), radius=PUSH_RADIUS)
                sign = away_from_edge(points, axis, sign, WORK_AREA_MIN, WORK_AREA_MAX,
                                      float(opts["front_margin"]))
                start, end = push_geometry(pos, float(b.top_z), table_z, axis, sign,
                                           float(opts["push_distance"]), opts["contact"],
                                           float(opts["press_depth"]), _half_extent(b, axis))
                yaw = 0.0 if axis == "x" else np.pi / 2
                pushes.append({"brick": b.id, "axis": axis, "sign": sign, "start": start,
                               "end": end, "yaw": yaw})
                pos = pos + unit(axis, sign) * float(opts["push_distance"])
        return Plan("panda.spread", region, {
            "region": region.id, "pushes": pushes, "safe_z": safe_z,
            **{k: opts[k] for k in ("push_speed", "speed", "return_home")},
        })

    def _plan_choice(self, belief: Any, choice: SpreadChoice, opts: dict[str, Any]) -> Plan:
        """Exactly the pushes a planner chose (``choose_perturbation``)."""
        try:
            b = belief.brick(choice.brick)
        except StopIteration:
            raise PrimitiveFailure(FailureReason.NO_TARGET,
                                   f"no brick {choice.brick} in the belief") from None
        region = choice.region
        points = np.asarray(region.points, dtype=float).reshape(-1, 3)
        table_z = float(belief.table_z)
        top = max(float(points[:, 2].max()) if len(points) else table_z, float(b.top_z))
        safe_z = max(top + float(opts["clearance"]), table_z + MIN_TRAVEL_HEIGHT)
        pos = top_center(b)
        pushes = []
        for axis, sign in choice.pushes:
            start, end = push_geometry(pos, float(b.top_z), table_z, axis, sign,
                                       float(opts["push_distance"]), opts["contact"],
                                       float(opts["press_depth"]), _half_extent(b, axis))
            pushes.append({"brick": b.id, "axis": axis, "sign": sign, "start": start,
                           "end": end, "yaw": 0.0 if axis == "x" else np.pi / 2})
            pos = pos + unit(axis, sign) * float(opts["push_distance"])
        return Plan("panda.spread", region, {
            "region": region.id, "pushes": pushes, "safe_z": safe_z,
            **{k: opts[k] for k in ("push_speed", "speed", "return_home")},
        })

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        d = plan.data
        safe_z = d["safe_z"]
        require_reachable(robot, [
            (f"push of brick {push['brick']} along {push['axis']}:", (pos[0], pos[1], z),
             push["yaw"])
            for push in d["pushes"] for pos in (push["start"], push["end"])
            for z in (pos[2], safe_z)])
        yield from guarded(robot, self._pushes(robot, d), d["return_home"])
        return {"region": d["region"],
                "pushes": [{"brick": p["brick"], "axis": p["axis"], "sign": p["sign"]}
                           for p in d["pushes"]]}

    @staticmethod
    def _pushes(robot: ArmRobot, d: dict[str, Any]) -> Iterator[None]:
        safe_z = d["safe_z"]
        first = d["pushes"][0]
        above = np.array([first["start"][0], first["start"][1], safe_z])
        yield from robot.transit_to(above, first["yaw"])
        yield from robot.close_gripper(grasp=False)
        for push in d["pushes"]:
            s, e, yaw = push["start"], push["end"], push["yaw"]
            yield from robot.move_to((s[0], s[1], safe_z), yaw, speed=d["speed"])
            yield from robot.move_to(s, yaw, speed=d["push_speed"] * 2)
            yield from robot.move_to(e, yaw, speed=d["push_speed"])
            yield from robot.move_to((e[0], e[1], safe_z), yaw, speed=d["push_speed"] * 2)
