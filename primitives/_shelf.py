"""What the shelf primitives share: finding a move's object in the belief, front-grasp poses,
the belief-side collision check, and the reach-in / pull-out motions of the front hand.

Everything that decides reads the :class:`~bt_clutter.beliefs.shelf.ShelfBelief`
and the a-priori shelf and hand geometry (:mod:`bt_clutter.domain.shelf`); the
motions go through the Robot protocol with ``approach="front"`` (gripper axis
along +X, level, or pitched down (``"front_pitched"``) where only that reaches: its
wrist then clears the support's front edge; :func:`choose_approach`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from bt_clutter.beliefs.shelf import TARGET_ID, TARGET_WORD, Move, ObjectBox, ShelfBelief
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.shelf import (
    FRONT_HAND,
    PITCHED_HAND,
    SHELF,
    TARGET,
    FrontHand,
    ShelfLayout,
)
from bt_clutter.geometry.shelf import (
    FreeMap,
    arm_rects,
    box_rects,
    grasp_x,
    rects_overlap,
    wall_rects,
)
from bt_clutter.geometry.shelf_moves import (
    HANDS,
    REMOVE_HANDS,
    collisions,
    hand_word,
    move_path,
    pick_rects,
    place_rects,
)
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives._common import retreat

FRONT = FRONT_HAND.approach  # the level hand
PITCHED = PITCHED_HAND.approach  # pitched down: reaches deeper (its wrist clears the support)
# Grasp height above the support: half the object's height, within these bounds (m): low
# enough to hold it steadily, high enough for the hand's housing to clear the support.
MIN_GRASP_HEIGHT = FRONT_HAND.min_grasp_height
MAX_GRASP_HEIGHT = FRONT_HAND.max_grasp_height
# How far a move's object may have drifted from where it was planned (m, footprint centre).
MATCH_DISTANCE = 0.04
# The hand waits this far in front of the shelf before reaching in (m, grasp target).
OUTSIDE_MARGIN = 0.05


def require_shelf_belief(belief: Any) -> ShelfBelief:
    if not isinstance(belief, ShelfBelief):
        raise PrimitiveFailure(FailureReason.NO_TARGET,
                               "no shelf belief yet (observe with pipeline: shelf first)")
    return belief


def as_move(target: Any) -> Move:
    """A :class:`Move` from a Move or its blackboard dict (``Move.as_dict``)."""
    if isinstance(target, Move):
        return target
    if isinstance(target, dict):
        try:
            return Move.from_dict(target)
        except (KeyError, TypeError, ValueError) as exc:
            raise PrimitiveFailure(FailureReason.NO_TARGET, f"not a shelf move: {exc}") from None
    raise PrimitiveFailure(FailureReason.NO_TARGET,
                           f"a shelf primitive needs a move, got {type(target).__name__}")


def object_reference(belief: ShelfBelief, target: Any) -> ObjectBox | None:
    """The box a target reference names, or None when ``target`` is no reference.

    A reference is ``{object: target}`` (the search target, once seen) or
    ``{object: ID}`` (a perceived object by its id in this belief; the target's is
    :data:`~bt_clutter.beliefs.shelf.TARGET_ID`), as a tree writes it
    (``primitive: {slot: remove, target: {object: target}}``) or a node puts it
    on the blackboard. A move (``source``) or a tray record (``tray_slot``) is not one."""
    if not isinstance(target, dict) or "object" not in target or target.keys() & {
            "source", "tray_slot", "kind"}:
        return None
    ident = target["object"]
    if ident == TARGET_WORD:
        ident = TARGET_ID
    if isinstance(ident, bool) or not isinstance(ident, int | np.integer):
        raise PrimitiveFailure(FailureReason.NO_TARGET,
                               f"an object reference names an id or {TARGET_WORD!r}, got {ident!r}")
    try:
        return belief.object(int(ident))
    except KeyError as exc:
        raise PrimitiveFailure(FailureReason.NO_TARGET, str(exc.args[0])) from None


def find_object(belief: ShelfBelief, lo: Any, hi: Any,
                tolerance: float = MATCH_DISTANCE) -> ObjectBox:
    """The perceived object standing where the box ``lo..hi`` was (ids change between
    observations): the one whose footprint centre is nearest, within ``tolerance``."""
    center = (np.asarray(lo, dtype=float)[:2] + np.asarray(hi, dtype=float)[:2]) / 2.0
    best, best_d = None, np.inf
    for o in belief.objects:
        d = float(np.linalg.norm(o.center[:2] - center))
        if d < best_d:
            best, best_d = o, d
    if best is None or best_d > tolerance:
        raise PrimitiveFailure(FailureReason.NO_TARGET,
                               f"no object near ({center[0]:.3f}, {center[1]:.3f}) any more")
    return best


@dataclass(frozen=True)
class FrontGrasp:
    """Where the hand closes on an object from the front, and where it waits outside."""

    x: float  # grasp target
    y: float
    z: float
    width: float  # the object's width across the fingers
    outside_x: float  # the grasp target in front of the shelf, before reaching in
    out_x: float  # the grasp target once the held object has been pulled out of the shelf

    def point(self, x: float | None = None, y: float | None = None,
              dz: float = 0.0) -> np.ndarray:
        return np.array([self.x if x is None else x, self.y if y is None else y, self.z + dz])


def front_grasp(lo: np.ndarray, hi: np.ndarray, support_z: float, hand: FrontHand = FRONT_HAND,
                layout: ShelfLayout = SHELF) -> FrontGrasp:
    """The front grasp of the box ``lo..hi`` standing on the support at ``support_z``."""
    depth, height = float(hi[0] - lo[0]), float(hi[2] - support_z)
    x = float(lo[0]) + min(hand.grasp_depth, depth / 2.0)
    z = support_z + float(np.clip(height / 2.0, MIN_GRASP_HEIGHT, MAX_GRASP_HEIGHT))
    outside = layout.front_x - OUTSIDE_MARGIN
    # Pulled out: the object's back a little in front of the shelf's front edge.
    out = min(outside, layout.front_x - 0.01 - (float(hi[0]) - x))
    return FrontGrasp(x, float((lo[1] + hi[1]) / 2.0), z, float(hi[1] - lo[1]), outside, out)


def label(box: ObjectBox) -> str:
    """How messages name a perceived box: ``the target`` or ``object ID``."""
    return "the target" if box.is_target else f"object {box.id}"


def check_path(belief: ShelfBelief, moving: ObjectBox, rects: np.ndarray,
               what: str, layout: ShelfLayout = SHELF) -> None:
    """``COLLISION`` (before moving) when footprints ``rects`` meet another object's box
    or the shelf's walls."""
    if len(rects) and rects_overlap(rects, wall_rects(layout)).any():
        raise PrimitiveFailure(FailureReason.COLLISION, f"{what} would hit the shelf's wall")
    # Every perceived box but the moving one (the target too, unless it is the one moved).
    others = [o for o in belief.perceived if o.id != moving.id]
    if not others or len(rects) == 0:
        return
    boxes = box_rects(np.array([o.lo for o in others]), np.array([o.hi for o in others]))
    hit = rects_overlap(rects, boxes).any(axis=0)
    if hit.any():
        names = ", ".join(label(others[i]) for i in np.flatnonzero(hit))
        raise PrimitiveFailure(FailureReason.COLLISION, f"{what} would hit {names}")


def check_free(belief: ShelfBelief, rect: tuple[float, float, float, float], what: str) -> None:
    """``COLLISION`` when a footprint is not known-free space in the voxel belief."""
    if belief.voxels is None:
        return
    if not FreeMap(belief.voxels).free(np.array([rect]))[0]:
        raise PrimitiveFailure(FailureReason.COLLISION, f"{what} is not known free space")


def require_front_reachable(robot: ArmRobot, poses: list[tuple[str, np.ndarray, float]],
                            approach: str = FRONT) -> None:
    """Every front pose checked before the arm moves (UNREACHABLE names the first)."""
    for what, pos, yaw in poses:
        if not robot.can_reach(pos, yaw, approach=approach):
            raise PrimitiveFailure(
                FailureReason.UNREACHABLE,
                f"{what} ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f}) has no IK solution "
                f"for the {'pitched' if approach == PITCHED else 'level'} front hand")


def footprint_conflict(check: Callable[[], None]) -> str:
    """Why ``check`` (a belief-side footprint check) refuses: its COLLISION detail, or ''."""
    try:
        check()
    except PrimitiveFailure as failure:
        if failure.reason != FailureReason.COLLISION:
            raise
        return failure.detail
    return ""


def choose_approach(check: Callable[[str], None], conflicts: Mapping[str, str] | str,
                    preferred: str = "") -> str:
    """The hand a motion runs with: ``preferred`` (the planned move's hand, from
    :func:`~bt_clutter.geometry.shelf_moves.move_path`; '' the level one) when
    ``check(hand)`` passes (every pose and line of the motion planned, without moving),
    else the other hand when its check passes and its footprint is clear on the belief:
    ``conflicts[hand]`` (why it would collide, '' if it would not; a string: the pitched
    hand's) makes that a COLLISION, never a motion into another object. Neither reaches:
    the preferred hand's UNREACHABLE."""
    if isinstance(conflicts, str):
        conflicts = {PITCHED: conflicts}
    first = preferred or FRONT
    other = PITCHED if first == FRONT else FRONT
    try:
        check(first)
        return first
    except PrimitiveFailure as planned:
        if planned.reason != FailureReason.UNREACHABLE:
            raise
        try:
            check(other)
        except PrimitiveFailure:
            raise planned from None
        if conflicts.get(other, ""):
            raise PrimitiveFailure(
                FailureReason.COLLISION,
                f"only the {'pitched' if other == PITCHED else 'level'} hand reaches, and "
                f"{conflicts[other]}") from None
        return other


def path_conflicts(kind: str, belief: ShelfBelief, moving: ObjectBox | None, lo: np.ndarray,
                   hi: np.ndarray, dest_lo: np.ndarray | None = None,
                   dest_hi: np.ndarray | None = None, tray_slot: int | None = None,
                   layout: ShelfLayout = SHELF) -> dict[str, str]:
    """Per hand (a remove's: the angled ones too), why the path of a ``kind`` move would
    meet another perceived box or the shelf's walls ('' if it would not): the planner's own
    :func:`~bt_clutter.geometry.shelf_moves.move_path`, every other perceived box (the
    target too, unless it is the one moved)."""
    others = [o for o in belief.perceived if moving is None or o.id != moving.id]
    olo = np.array([o.lo for o in others]).reshape(-1, 3)
    ohi = np.array([o.hi for o in others]).reshape(-1, 3)
    out = {}
    for hand in REMOVE_HANDS if kind == "remove" else HANDS:
        path = move_path(kind, lo, hi, belief.support_z, olo, ohi, dest_lo, dest_hi,
                         tray_slot=0 if tray_slot is None and kind != "pick" else tray_slot,
                         approach=hand.approach, layout=layout,
                         across_cap=across_cap(moving))
        out[hand.approach] = "" if path.ok else _conflict_detail(
            kind, hand, moving, lo, hi, dest_lo, dest_hi, others, olo, ohi, layout)
    return out


def across_cap(box: ObjectBox | None) -> float | None:
    """The target's known footprint diagonal (its extent across turned fingers at most),
    None for any other object."""
    return TARGET.diagonal if box is not None and box.is_target else None


def _conflict_detail(kind: str, hand: FrontHand, moving: ObjectBox | None, lo: np.ndarray,
                     hi: np.ndarray, dest_lo: np.ndarray | None, dest_hi: np.ndarray | None,
                     others: list[ObjectBox], olo: np.ndarray, ohi: np.ndarray,
                     layout: ShelfLayout) -> str:
    """What a refused path meets, by part: the hand reaching in, or the object carried in
    and the hand placing it."""
    who = "the hand" if hand.approach == FRONT else f"the {hand_word(hand)} hand"
    parts = []
    if kind in ("pick", "remove"):
        name = label(moving) if moving else "the object"
        parts.append((pick_rects(hand, lo, hi, layout, across_cap(moving)),
                      f"{who} reaching for {name}",
                      f"the arm behind {who} reaching for {name}", _arm_rows(hand, lo, hi, layout)))
    if kind in ("pick", "replace") and dest_lo is not None and dest_hi is not None:
        cx, cy = (float(dest_lo[0] + dest_hi[0]) / 2.0, float(dest_lo[1] + dest_hi[1]) / 2.0)
        what = label(moving) if moving else "the object"
        parts.append((place_rects(hand, dest_lo, dest_hi, layout),
                      f"{what} carried to ({cx:.3f}, {cy:.3f})",
                      f"the arm behind {who} placing {what} at ({cx:.3f}, {cy:.3f})",
                      _arm_rows(hand, dest_lo, dest_hi, layout)))
    for rects, what, by_arm, n_arm in parts:
        hits, walls = collisions(rects, olo, ohi, layout)
        if walls:
            return f"{what} would hit the shelf's wall"
        if hits:
            # The arm's band is the footprints' last rectangle (grasp_rects): when only it
            # meets them, the message says so (the elbow and forearm, beside a deep grasp).
            hand_hits = set(collisions(rects[: len(rects) - n_arm], olo, ohi, layout)[0])
            if n_arm and not hand_hits & set(hits):
                what = by_arm
            return f"{what} would hit {', '.join(label(others[i]) for i in hits)}"
    return f"{who}'s path would meet something"


def _arm_rows(hand: FrontHand, lo: np.ndarray, hi: np.ndarray, layout: ShelfLayout) -> int:
    """How many rectangles (0 or 1) of a grasp's footprints at the box ``lo..hi`` are the
    arm's band (the last ones: grasp_rects)."""
    return len(arm_rects(hand, layout.front_x, grasp_x((lo, hi), hand),
                         float(lo[1] + hi[1]) / 2.0))


def require_clear(conflicts: Mapping[str, str], approach: str) -> None:
    """``COLLISION`` (before moving) when the planned hand's path meets something."""
    if conflicts.get(approach or FRONT, ""):
        raise PrimitiveFailure(FailureReason.COLLISION, conflicts[approach or FRONT])


def clear_hand(conflicts: Mapping[str, str], approach: str) -> str:
    """The hand a move is checked and made with: the planned one (``approach``); with none,
    the level one, else the pitched one where only its way is clear on the belief (its
    arm's band included: the planner's choice for a deep object, which the level hand does
    not reach anyway). ``COLLISION`` before moving when that hand's way is not clear."""
    if not approach and conflicts.get(FRONT) and conflicts.get(PITCHED) == "":
        approach = PITCHED
    require_clear(conflicts, approach)
    return approach


def reach_in(robot: ArmRobot, outside: np.ndarray, inside: np.ndarray, yaw: float,
             slow: float, approach: str = FRONT) -> Iterator[None]:
    """From wherever the arm is to ``outside`` (in front of the shelf: joint space, folded
    on the way when the base turns far), then straight in."""
    pos, _ = robot.ee_pose(approach)
    if float(np.linalg.norm(pos - outside)) > 0.01:
        yield from robot.transit_to(outside, yaw, approach=approach)
    yield from robot.move_to(inside, yaw, slow, approach=approach)


def pull_out(robot: ArmRobot, layout: ShelfLayout = SHELF, speed: float = 0.08,
             yaw: float = 0.0, approach: str = FRONT) -> Iterator[None]:
    """Straight back out of the shelf (the hand's grasp target to in front of it)."""
    pos, _ = robot.ee_pose(approach)
    x_out = layout.front_x - OUTSIDE_MARGIN
    if pos[0] > x_out:
        yield from robot.move_to((x_out, pos[1], pos[2]), yaw, speed, approach=approach)


def as_shelf_failure(failure: PrimitiveFailure) -> PrimitiveFailure:
    """A motion that timed out short of its goal inside the shelf was stopped by
    something in its way: that is a ``collision`` (sensed: the arm's tracking)."""
    if failure.reason == FailureReason.TIMEOUT:
        return PrimitiveFailure(FailureReason.COLLISION, f"stopped short of the goal "
                                f"(something in the way): {failure.detail}")
    return failure


def retreat_from_shelf(robot: ArmRobot, yaw: float = 0.0,
                       approach: str = FRONT) -> Iterator[None]:
    """Best effort after a failure: open, pull out of the shelf, go home (never raises)."""
    try:
        yield from robot.open_gripper()
        yield from pull_out(robot, yaw=yaw, approach=approach)
    except PrimitiveFailure:
        pass
    yield from retreat(robot, unless_home=False)


def held(robot: ArmRobot, empty_width: float) -> bool:
    """Whether the fingers still hold something (sensed gripper width)."""
    return robot.gripper_width() >= empty_width


def carry(robot: ArmRobot, motion: Iterator[None], empty_width: float,
          what: str) -> Iterator[None]:
    """Run ``motion`` while holding an object: ``DROPPED`` as soon as the fingers close on
    nothing."""
    for _ in motion:
        if not held(robot, empty_width):
            raise PrimitiveFailure(FailureReason.DROPPED, f"{what} fell out of the gripper")
        yield
    if not held(robot, empty_width):
        raise PrimitiveFailure(FailureReason.DROPPED, f"{what} fell out of the gripper")
