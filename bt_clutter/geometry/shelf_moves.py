"""One reach and hand model of a shelf move, for the planner and the primitives.

The shelf planner proposes a move together with the hand that makes it (level or
pitched), the holding-tray slot a remove puts its object on, and the footprints of
the whole path the primitive will execute; the primitive checks the same move with
the same function (:func:`move_path`) before the arm moves. So a move the primitive
would refuse on the belief is never proposed: the hand is chosen by where the
robot's reach model (:class:`~bt_clutter.geometry.shelf.FrontReach`) reaches every
grasp of the move — the source, the destination, the tray slot — and the path of
that hand is checked against every other perceived box and the shelf's walls.

A move's hand: the level hand when it reaches every pose of the move, else the
pitched one when that does (its housing comes nearer the fingers, so its footprint
is larger); the tray slot of a remove: the farthest usable slot (the hand comes in
along +X at the tray's height, so a slot behind an occupied one is not usable),
nearer ones only when no hand reaches the farthest with a clear path.

    >>> import numpy as np
    >>> lo, hi = np.array([0.45, -0.03, 0.62]), np.array([0.50, 0.03, 0.72])
    >>> path = move_path("pick", lo, hi, 0.62, np.zeros((0, 3)), np.zeros((0, 3)),
    ...                  dest_lo=lo + [0.0, 0.15, 0.0], dest_hi=hi + [0.0, 0.15, 0.0])
    >>> path.approach, path.ok
    ('front', True)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bt_clutter.domain.shelf import (
    ANGLED_HANDS,
    FRONT_HAND,
    PITCHED_HAND,
    SHELF,
    TRAY,
    FrontHand,
    ShelfLayout,
    TrayLayout,
)
from bt_clutter.geometry.shelf import (
    OUTSIDE,
    FrontReach,
    across_width,
    box_rects,
    grasp_rects,
    grasp_x,
    rects_overlap,
    wall_rects,
)

HANDS: tuple[FrontHand, FrontHand] = (FRONT_HAND, PITCHED_HAND)
# A remove's hands: the angled ones last, where neither straight one reaches (an outer
# column's second row); they take the object out and hand over to the pitched hand's tray leg.
REMOVE_HANDS: tuple[FrontHand, ...] = (*HANDS, *ANGLED_HANDS)
PICK, REMOVE, REPLACE = "pick", "remove", "replace"
# Why a move is refused (the primitives' failure reasons).
UNREACHABLE, COLLISION = "unreachable", "collision"


def hand_named(approach: str) -> FrontHand:
    """The front hand of ``approach`` (``front``, ``front_pitched`` or an angled one)."""
    for hand in REMOVE_HANDS:
        if hand.approach == approach:
            return hand
    raise ValueError(f"no front hand {approach!r} (one of {[h.approach for h in REMOVE_HANDS]})")


def grasp_height(lo: np.ndarray, hi: np.ndarray, support_z: float,
                 hand: FrontHand = FRONT_HAND) -> float:
    """The grasp target's height: half the object's, within the hand's bounds."""
    return support_z + float(np.clip((float(hi[2]) - support_z) / 2.0, hand.min_grasp_height,
                                     hand.max_grasp_height))


def usable_tray_slots(occupied: Sequence[int], tray: TrayLayout = TRAY) -> list[int]:
    """The free slots a hand coming in along +X at the tray's height can put an object on:
    every slot nearer the robot than it free (else the carried object sweeps it off)."""
    nearest = min(occupied, default=tray.slots)
    return list(range(min(nearest, tray.slots)))


def place_rects(hand: FrontHand, dlo: np.ndarray, dhi: np.ndarray,
                layout: ShelfLayout = SHELF) -> np.ndarray:
    """Footprints of an object carried in from the front to ``dlo..dhi`` and of the hand
    placing it."""
    carried = np.array([[layout.front_x - OUTSIDE, dlo[1], dhi[0], dhi[1]]])
    xg = grasp_x((dlo, dhi), hand)
    return np.vstack([carried, grasp_rects(hand, layout.front_x, xg, float(dlo[1] + dhi[1]) / 2.0,
                                           float(dhi[1] - dlo[1]))])


def pick_rects(hand: FrontHand, lo: np.ndarray, hi: np.ndarray,
               layout: ShelfLayout = SHELF, across_cap: float | None = None) -> np.ndarray:
    """Footprints of the hand reaching for the box ``lo..hi`` (and pulling it out;
    ``across_cap``: :func:`~bt_clutter.geometry.shelf.across_width`'s cap)."""
    return grasp_rects(hand, layout.front_x, grasp_x((lo, hi), hand), float(lo[1] + hi[1]) / 2.0,
                       across_width(hand, lo, hi, across_cap), inside=interior_bounds(layout))


def interior_bounds(layout: ShelfLayout = SHELF) -> tuple[float, float, float]:
    """The shelf interior's lateral bounds and its back (an angled hand's footprints are
    cut to them: its walls are the reach model's)."""
    return (layout.center_y - layout.half_width, layout.center_y + layout.half_width,
            layout.back_x)


def hand_word(hand: FrontHand) -> str:
    """How messages name a hand: level, pitched or angled."""
    return "angled" if hand.heading_deg else "pitched" if hand.approach != "front" else "level"


@dataclass(frozen=True)
class MovePath:
    """A front pick-and-place (``pick``, ``remove`` to the tray, ``replace`` from it) as the
    robot will make it: the hand, the tray slot (remove, replace), the footprints its
    path covers inside the shelf (the hand's and the carried object's) and what they meet
    (indices into the other boxes given; ``walls``). ``reason`` is empty when the move is
    feasible on the belief, else ``unreachable`` (no hand reaches every pose; ``hand``
    then the level one) or ``collision`` (``detail`` says what)."""

    kind: str
    hand: FrontHand
    tray_slot: int | None
    rects: np.ndarray
    hits: tuple[int, ...] = ()
    walls: bool = False
    reason: str = ""
    detail: str = ""

    @property
    def ok(self) -> bool:
        return not self.reason

    @property
    def approach(self) -> str:
        return self.hand.approach


def path_rects(kind: str, hand: FrontHand, lo: np.ndarray, hi: np.ndarray,
               dlo: np.ndarray | None, dhi: np.ndarray | None,
               layout: ShelfLayout = SHELF, across_cap: float | None = None) -> np.ndarray:
    """Every footprint inside the shelf of a move of ``kind`` made with ``hand``: the hand
    reaching for the object (``pick``, ``remove``), and the object carried in to
    ``dlo..dhi`` and the hand placing it (``pick``, ``replace``). The tray stands outside
    the shelf: nothing of a path there is inside."""
    parts = []
    if kind in (PICK, REMOVE):
        parts.append(pick_rects(hand, lo, hi, layout, across_cap))
    if kind in (PICK, REPLACE):
        assert dlo is not None and dhi is not None
        parts.append(place_rects(hand, dlo, dhi, layout))
    return np.vstack(parts) if parts else np.zeros((0, 4))


def reach_poses(kind: str, hand: FrontHand, lo: np.ndarray, hi: np.ndarray,
                dlo: np.ndarray | None, dhi: np.ndarray | None, tray_slot: int | None,
                tray: TrayLayout = TRAY) -> list[tuple[str, float, float]]:
    """The poses of a move the reach model must reach: ``("grasp", x, y)`` on the shelf
    (the source, the destination), ``("tray", slot, depth)`` on the tray."""
    poses: list[tuple[str, float, float]] = []
    if kind in (PICK, REMOVE):
        poses.append(("grasp", grasp_x((lo, hi), hand), float(lo[1] + hi[1]) / 2.0))
    if kind in (REMOVE, REPLACE):
        assert tray_slot is not None
        poses.append(("tray", float(tray_slot), float(hi[0] - lo[0])))
    if kind in (PICK, REPLACE):
        assert dlo is not None and dhi is not None
        poses.append(("grasp", grasp_x((dlo, dhi), hand), float(dlo[1] + dhi[1]) / 2.0))
    return poses


def reaches(reach: FrontReach | None, hand: FrontHand,
            poses: Sequence[tuple[str, float, float]]) -> bool:
    """Whether the reach model reaches every pose with ``hand`` (no model: it does)."""
    if reach is None:
        return True
    return all(reach.reaches_tray(int(a), b, hand.approach) if table == "tray"
               else bool(reach.reachable(table, a, b, hand.approach)[0])
               for table, a, b in poses)


def collisions(rects: np.ndarray, others_lo: np.ndarray, others_hi: np.ndarray,
               layout: ShelfLayout = SHELF) -> tuple[tuple[int, ...], bool]:
    """Which of the other boxes (indices) and whether the shelf's walls ``rects`` meet."""
    if len(rects) == 0:
        return (), False
    walls = bool(rects_overlap(rects, wall_rects(layout)).any())
    others_lo = np.asarray(others_lo, dtype=float).reshape(-1, 3)
    if len(others_lo) == 0:
        return (), walls
    boxes = box_rects(others_lo, np.asarray(others_hi, dtype=float).reshape(-1, 3))
    hit = rects_overlap(rects, boxes).any(axis=0)
    return tuple(int(i) for i in np.flatnonzero(hit)), walls


def move_path(kind: str, lo: np.ndarray, hi: np.ndarray, support_z: float,
              others_lo: np.ndarray, others_hi: np.ndarray,
              dest_lo: np.ndarray | None = None, dest_hi: np.ndarray | None = None, *,
              tray_slot: int | None = None, tray_occupied: Sequence[int] = (),
              reach: FrontReach | None = None, approach: str | None = None,
              layout: ShelfLayout = SHELF, tray: TrayLayout = TRAY,
              across_cap: float | None = None) -> MovePath:
    """The path a front pick-and-place of the box ``lo..hi`` is made on (see the module
    docstring): ``kind`` ``pick`` (to ``dest_lo..dest_hi``), ``remove`` (to ``tray_slot``,
    or the farthest usable slot given ``tray_occupied``) or ``replace`` (``lo..hi`` the box
    on ``tray_slot``; placed at ``dest_lo..dest_hi`` on the shelf). ``approach`` fixes the
    hand (a planned move's); else the level hand where the reach model reaches every pose
    of the move, else the pitched one (a remove: else the angled hands, for a box at most
    their grasp width across their fingers, ``across_cap`` capping that extent); of the
    slots of a remove, the farthest with such a hand and a clear path. The footprints are
    checked against the other boxes ``others_lo..others_hi`` (not the moved one) and the
    shelf's walls."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    dlo = None if dest_lo is None else np.asarray(dest_lo, dtype=float)
    dhi = None if dest_hi is None else np.asarray(dest_hi, dtype=float)
    slots: list[int | None] = (list(usable_tray_slots(tray_occupied, tray)[::-1])
                               if kind == REMOVE and tray_slot is None else [tray_slot])
    hands = ((REMOVE_HANDS if kind == REMOVE else HANDS) if approach is None
             else (hand_named(approach),))
    first: MovePath | None = None
    for slot in slots:
        for hand in hands:
            if hand.heading_deg and across_width(hand, lo, hi, across_cap) > hand.max_grasp_width:
                continue  # turned, too wide across the fingers
            if approach is None and not reaches(reach, hand,
                                                reach_poses(kind, hand, lo, hi, dlo, dhi, slot, tray)):
                continue
            rects = path_rects(kind, hand, lo, hi, dlo, dhi, layout, across_cap)
            hits, walls = collisions(rects, others_lo, others_hi, layout)
            if not hits and not walls:
                return MovePath(kind, hand, slot, rects)
            if first is None:
                what = "the shelf's wall" if walls else ", ".join(f"box {i}" for i in hits)
                first = MovePath(kind, hand, slot, rects, hits, walls, COLLISION,
                                 f"the {hand_word(hand)} hand's "
                                 f"path would hit {what}")
    if first is not None:
        return first
    if not slots:
        return MovePath(kind, FRONT_HAND, None, np.zeros((0, 4)), reason="blocked",
                        detail="the holding tray is full")
    return MovePath(kind, FRONT_HAND, slots[0], np.zeros((0, 4)), reason=UNREACHABLE,
                    detail="no front hand reaches every pose of the move")
