"""Helpers shared by the Panda primitives: choosing targets on a belief, brick geometry.

Everything here is pure: it reads a :class:`~perception.types.TableBelief`
and never touches a simulator.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any, ClassVar, NamedTuple

import numpy as np

from bt_clutter.beliefs.table import Brick, Region, RegionState, TableBelief
from bt_clutter.contracts import ArmRobot, HasArm
from bt_clutter.domain.vectors import Point
from bt_clutter.primitive import FailureReason, PrimitiveFailure, reference_kind, referenced

# The lowest a hand moving between pushes or above a brick may travel over the table
# (m, grasp target): clear of any brick lying flat or on its side.
MIN_TRAVEL_HEIGHT = 0.06


def require_belief(belief: Any) -> TableBelief:
    if belief is None or not hasattr(belief, "bricks"):
        raise PrimitiveFailure(FailureReason.NO_TARGET, "no belief yet (observe first)")
    return belief


def top_center(brick: Brick, depth: float = 0.005) -> np.ndarray:
    """(x, y) of the brick's top face: the mean of its points near ``top_z``.

    The camera also sees side faces, which pull the plain centroid towards the
    camera; the top face is what a top-down grasp or push aims at.
    """
    pts = np.asarray(brick.points, dtype=float)
    if len(pts):
        top = pts[pts[:, 2] >= brick.top_z - depth]
        if len(top) >= 3:
            return top[:, :2].mean(axis=0)
    return np.asarray(brick.centroid, dtype=float)[:2]


def _nearest_distances(belief: TableBelief, bricks: list[Brick]) -> dict[int, float]:
    out: dict[int, float] = {}
    for b in bricks:
        others = [o for o in belief.bricks if o.id != b.id]
        if not others:
            out[b.id] = np.inf
            continue
        c = np.asarray(b.centroid)[:2]
        out[b.id] = float(min(np.linalg.norm(np.asarray(o.centroid)[:2] - c) for o in others))
    return out


def most_isolated(belief: TableBelief, bricks: list[Brick]) -> Brick:
    """Fewest neighbours first, then farthest from any other brick, then lowest id."""
    dist = _nearest_distances(belief, bricks)
    return min(bricks, key=lambda b: (b.neighbours, -dist[b.id], b.id))


def most_neighbours(bricks: list[Brick], center: np.ndarray | None = None) -> Brick:
    """The brick touching most others (thesis: B); ties: nearest ``center``, then lowest id."""
    def key(b: Brick) -> tuple[float, float, int]:
        d = 0.0 if center is None else float(np.linalg.norm(np.asarray(b.centroid)[:2] - center[:2]))
        return (-b.neighbours, d, b.id)

    return min(bricks, key=key)


def _tabletop_reference(belief: Any, target: Any) -> Any:
    """A target reference of the tabletop as what it names: ``{object: ID}`` -> the
    brick id, ``{region: ID}`` -> the Region (``{object: target}``: the tabletop has no
    search target)."""
    if referenced(target, "object") == "target":
        raise PrimitiveFailure(FailureReason.NO_TARGET, "the tabletop has no search target "
                               "({object: target}); name a brick: {object: ID}")
    region = referenced(target, "region")
    if region is not target:
        if isinstance(region, bool) or not isinstance(region, int | np.integer):
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"a region reference names a "
                                   f"region id, got {region!r}")
        try:
            return belief.region(int(region))
        except StopIteration:
            raise PrimitiveFailure(FailureReason.NO_TARGET,
                                   f"no region {region} in the belief") from None
    return referenced(target, "object")


def resolve_brick(belief: Any, target: Any) -> Brick:
    """A Brick, a brick id (``{object: ID}``), a Region (``{region: ID}``: its most
    isolated brick) or None (the most isolated brick of the belief, preferring
    uncluttered regions)."""
    belief = require_belief(belief)
    target = _tabletop_reference(belief, target)
    if isinstance(target, Brick):
        return target
    if isinstance(target, int | np.integer) and not isinstance(target, bool):
        try:
            return belief.brick(int(target))
        except StopIteration:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"no brick {target} in the belief") from None
    if isinstance(target, Region):
        bricks = belief.bricks_in(target)
        if not bricks:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"region {target.id} holds no brick")
        return most_isolated(belief, bricks)
    if target is None:
        if not belief.bricks:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no brick on the table")
        candidates = belief.isolated_bricks() or list(belief.bricks)
        return most_isolated(belief, candidates)
    raise PrimitiveFailure(FailureReason.NO_TARGET, f"cannot pick {type(target).__name__} {target!r}")


def resolve_region(belief: Any, target: Any, prefer: tuple[RegionState, ...]) -> Region:
    """A Region (``{region: ID}``), a region id, a Brick (its region; ``{object: ID}``) or
    None: the region in the first state of ``prefer`` that has most bricks (any region
    with most bricks if none is)."""
    belief = require_belief(belief)
    names_brick = reference_kind(target) == "object"
    target = _tabletop_reference(belief, target)
    if names_brick or isinstance(target, Brick):  # a brick: its region
        target = resolve_brick(belief, target).region
    if isinstance(target, Region):
        return target
    if isinstance(target, int | np.integer) and not isinstance(target, bool):
        try:
            return belief.region(int(target))
        except StopIteration:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"no region {target} in the belief") from None
    if target is None:
        regions = [r for r in belief.regions if belief.bricks_in(r)]
        if not regions:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no region with bricks")
        for state in prefer:
            of_state = [r for r in regions if r.state == state]
            if of_state:
                return max(of_state, key=lambda r: (len(belief.bricks_in(r)), -r.id))
        return max(regions, key=lambda r: (len(belief.bricks_in(r)), -r.id))
    raise PrimitiveFailure(FailureReason.NO_TARGET, f"not a region: {type(target).__name__} {target!r}")


def retreat(robot: ArmRobot, unless_home: bool = True) -> Iterator[None]:
    """Best effort: open nothing, just go home so the camera sees the scene (never raises;
    ``unless_home``: not when it is there already)."""
    try:
        if not (unless_home and robot.at_home()):
            yield from robot.go_home()
    except Exception:  # a failing retreat must not hide the primitive's own failure
        robot.halt()


def require_reachable(robot: ArmRobot, poses: Iterable[tuple[str, Point, float]]) -> None:
    """Check every ``(what, position, yaw)`` of a motion before the arm moves: the first
    without an IK solution raises UNREACHABLE naming it, with the arm still."""
    for what, pos, yaw in poses:
        if not robot.can_reach(pos, yaw):
            raise PrimitiveFailure(
                FailureReason.UNREACHABLE,
                f"{what} ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f}) has no IK solution")


def guarded(robot: ArmRobot, motion: Iterator[None], return_home: bool,
            open_on_failure: bool = False) -> Iterator[None]:
    """Run ``motion``; when it fails, (open the gripper and) retreat home, then re-raise;
    when it succeeds, go home if ``return_home`` (out of the camera's view)."""
    try:
        yield from motion
    except PrimitiveFailure:
        if open_on_failure:
            yield from robot.open_gripper()
        yield from retreat(robot)
        raise
    if return_home:
        yield from robot.go_home()


def region_cloud(region: Region, bricks: list[Brick]) -> np.ndarray:
    """(n, 3) the region's cloud, or its bricks' points when it has none."""
    points = np.asarray(region.points, dtype=float)
    if len(points) == 0:
        points = np.concatenate([np.asarray(b.points, dtype=float).reshape(-1, 3) for b in bricks])
    return points


class RegionTarget(NamedTuple):
    """A region a primitive acts on, with what it reads of it."""

    belief: TableBelief
    region: Region
    bricks: list[Brick]  # not empty
    points: np.ndarray  # (n, 3) its cloud (:func:`region_cloud`)


def target_region(belief: Any, target: Any, prefer: tuple[RegionState, ...]) -> RegionTarget:
    """The region ``target`` names (:func:`resolve_region`) on the belief, its bricks
    (NO_TARGET when it holds none) and its cloud."""
    belief = require_belief(belief)
    region = resolve_region(belief, target, prefer)
    bricks = belief.bricks_in(region)
    if not bricks:
        raise PrimitiveFailure(FailureReason.NO_TARGET, f"region {region.id} holds no brick")
    return RegionTarget(belief, region, bricks, region_cloud(region, bricks))


def travel_z(points: np.ndarray, tops: Iterable[float], table_z: float,
             clearance: float) -> float:
    """The height the hand travels at above a region (grasp target, m): ``clearance`` over
    its highest point or brick top, and at least :data:`MIN_TRAVEL_HEIGHT` over the table."""
    top = max(float(np.max(points[:, 2])) if len(points) else table_z, max(tops))
    return max(top + clearance, table_z + MIN_TRAVEL_HEIGHT)


class ArmPrimitive:
    """Base of the Panda primitives: they need a world with an arm (a tree binding one
    in another world is refused at load); halting on pre-emption holds the arm where it is."""

    requires: ClassVar[tuple[type, ...]] = (HasArm,)

    def halt(self, robot: ArmRobot) -> None:
        robot.halt()
