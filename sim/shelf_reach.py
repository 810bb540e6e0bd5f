"""The shelf robot's reach model (:class:`~bt_clutter.geometry.shelf.FrontReach`): where
the front hand, level and pitched, reaches into the shelf and onto the tray slots, from
IK among the shelf's boards (a-priori geometry, no object consulted). Computing it takes
15-40 s of IK, so it is kept per process and on disk (:func:`reach_cache_file`).
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import sys
from pathlib import Path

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
from bt_clutter.geometry.shelf import ANGLED_LINE_X, OUTSIDE, FrontReach
from bt_clutter.sim.panda import PandaRobot

# The robot's reach model for the planner (FrontReach): lateral offsets and depths sampled,
# the offsets halved (this many times) where neighbouring depths differ by more than
# REACH_REFINE (m: near the walls, where the hand's housing meets them).
REACH_Y_STEP = 0.025
REACH_X_STEP = 0.02
REACH_REFINE = 0.05
REACH_REFINEMENTS = 3
# The angled hands' lines (named by their offset at ANGLED_LINE_X): every ANGLED_Y_STEP
# from ANGLED_MIN_Y from the middle to the walls (nearer the middle the pitched hand reaches).
ANGLED_Y_STEP = 0.0125
ANGLED_MIN_Y = 0.15
ANGLED_X_STEP = 0.01  # finer than REACH_X_STEP: the second row's grasps lie near its end


def front_reach(robot: PandaRobot, layout: ShelfLayout = SHELF, tray: TrayLayout = TRAY
                ) -> FrontReach:
    """The reach table of this layout and tray: from the process cache, the disk cache
    (:func:`reach_cache_file`: the same layout, hands and robot code give the same
    table), or computed."""
    key = (layout, tray, FRONT_HAND, PITCHED_HAND, ANGLED_HANDS)
    if key not in _REACH_CACHE:
        path = reach_cache_file(layout, tray)
        reach = load_front_reach(path) if path is not None else None
        if reach is None:
            reach = compute_front_reach(robot, layout)
            if path is not None:
                save_front_reach(path, reach)
        _REACH_CACHE[key] = reach
    return _REACH_CACHE[key]


_REACH_CACHE: dict[tuple[ShelfLayout, TrayLayout, FrontHand, FrontHand, tuple[FrontHand, ...]],
                   FrontReach] = {}
REACH_FIELDS = ("ys", "grasp_x", "push_x", "pitched_grasp_x", "pitched_push_x", "tray_depths",
                "tray_reached", "angled_ys", "angled_grasp_x")


def reach_cache_file(layout: ShelfLayout = SHELF, tray: TrayLayout = TRAY) -> Path | None:
    """Where the reach table of this layout is kept: ``$BT_CLUTTER_CACHE`` (default
    ``~/.cache/bt-clutter``), named by a hash of the layout, the tray, both hands and the
    source of the robot (every module of its class) and this module (any change there
    computes it afresh); None when ``BT_CLUTTER_CACHE`` is empty (no disk cache)."""
    root = os.environ.get("BT_CLUTTER_CACHE", str(Path.home() / ".cache" / "bt-clutter"))
    if not root:
        return None
    digest = hashlib.sha256(repr((layout, tray, FRONT_HAND, PITCHED_HAND, ANGLED_HANDS)).encode())
    robot = [sys.modules[c.__module__].__file__ or "" for c in PandaRobot.__mro__
             if c.__module__.startswith("bt_clutter.")]
    for source in (__file__, *robot):
        digest.update(Path(source).read_bytes())
    return Path(root) / f"front-reach-{digest.hexdigest()[:16]}.npz"


def load_front_reach(path: Path) -> FrontReach | None:
    """The cached table, or None when there is none (or it cannot be read)."""
    try:
        with np.load(path) as data:
            return FrontReach(*(np.array(data[k]) for k in REACH_FIELDS))
    except (OSError, KeyError, ValueError):
        return None


def save_front_reach(path: Path, reach: FrontReach) -> None:
    """Keep the table (best effort: a read-only disk only costs the recomputation)."""
    with contextlib.suppress(OSError):
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, **{k: getattr(reach, k) for k in REACH_FIELDS})
        tmp.replace(path)


def compute_front_reach(robot: PandaRobot, layout: ShelfLayout = SHELF,
                        hands: tuple[FrontHand, FrontHand] = (FRONT_HAND, PITCHED_HAND)
                        ) -> FrontReach:
    """The deepest grasp (at the middle grasp height) and push pose the robot
    reaches along straight lines in from the front, level and pitched, every
    :data:`REACH_Y_STEP` across the shelf and finer where the reach changes fast (see
    :meth:`PandaRobot.front_reach_x`)."""
    half = layout.half_width
    xs = np.round(np.arange(layout.front_x - OUTSIDE / 2.0, layout.back_x + 1e-9, REACH_X_STEP), 4)
    z = layout.support_z

    def tables_at(ys: np.ndarray) -> np.ndarray:
        out = []
        for hand in hands:
            height = (z + (hand.min_grasp_height + hand.max_grasp_height) / 2.0,)
            out.append(robot.front_reach_x(ys, xs, height, 0.0, hand.approach))
            out.append(robot.front_reach_x(ys, xs, (z + hand.push_height,), math.pi / 2,
                                           hand.approach))
        return np.array(out)

    ys = np.round(np.arange(-half, half + 1e-9, REACH_Y_STEP), 4) + layout.center_y
    tables = tables_at(ys)
    for _ in range(REACH_REFINEMENTS):
        filled = np.nan_to_num(tables, nan=0.0)
        steep = np.flatnonzero((np.abs(np.diff(filled, axis=1)) > REACH_REFINE).any(axis=0))
        if len(steep) == 0:
            break
        mid = (ys[steep] + ys[steep + 1]) / 2.0
        ys = np.concatenate([ys, mid])
        tables = np.concatenate([tables, tables_at(mid)], axis=1)
        order = np.argsort(ys)
        ys, tables = ys[order], tables[:, order]
    depths, reached = tray_reach(robot, hands)
    angled_ys, angled_x = angled_reach(robot, layout)
    return FrontReach(ys, tables[0], tables[1], tables[2], tables[3], tray_depths=depths,
                      tray_reached=reached, angled_ys=angled_ys, angled_grasp_x=angled_x)


def angled_reach(robot: PandaRobot, layout: ShelfLayout = SHELF,
                 hands: tuple[FrontHand, ...] = ANGLED_HANDS) -> tuple[np.ndarray, np.ndarray]:
    """The angled hands' lines (their offsets at :data:`ANGLED_LINE_X`, the left hand's
    > 0, the right one's < 0) and the deepest grasp x each reaches along its line."""
    z = layout.support_z
    xs = np.round(np.arange(layout.front_x - OUTSIDE / 2.0, layout.back_x + 1e-9, ANGLED_X_STEP),
                  4)
    side = np.round(np.arange(ANGLED_MIN_Y, layout.half_width + 1e-9, ANGLED_Y_STEP), 4)
    ys, out = [], []
    for hand in sorted(hands, key=lambda h: h.heading_deg):
        sign = 1.0 if hand.heading_deg > 0 else -1.0
        offsets = layout.center_y + sign * (side if sign > 0 else side[::-1])
        height = (z + (hand.min_grasp_height + hand.max_grasp_height) / 2.0,)
        ys.append(offsets)
        out.append(robot.front_reach_x(offsets, xs, height, 0.0, hand.approach,
                                       x_ref=ANGLED_LINE_X))
    return np.concatenate(ys), np.concatenate(out)


# Object depths the tray's reach table is sampled at (m).
TRAY_REACH_DEPTHS = (0.03, 0.05, 0.07, 0.09)
TRAY_LIFT = 0.015  # a carried object is lifted this much (the pick-and-places' default)


def tray_reach(robot: PandaRobot, hands: tuple[FrontHand, FrontHand] = (FRONT_HAND, PITCHED_HAND),
               tray: TrayLayout = TRAY) -> tuple[np.ndarray, np.ndarray]:
    """Per hand, tray slot and object depth: whether the hand reaches every pose of a place
    on or pick from the slot (waiting in front, pulled out, the grasp; lifted and not; at
    the lowest and highest grasp height). The planner picks a remove's hand and slot by it,
    as the primitive will (the level hand cannot wait in front of slot 0, x ~0.16 m)."""
    depths = np.array(TRAY_REACH_DEPTHS)
    out = np.zeros((len(hands), tray.slots, len(depths)), dtype=bool)
    for h, hand in enumerate(hands):
        for slot in range(tray.slots):
            x, y = tray.slot_xy(slot)
            for k, depth in enumerate(depths):
                lo = x - depth / 2.0
                xs = (lo - tray.retreat, lo - 0.03, lo + min(hand.grasp_depth, depth / 2.0))
                zs = (tray.top_z + hand.min_grasp_height, tray.top_z + hand.max_grasp_height)
                out[h, slot, k] = all(
                    robot.can_reach(np.array([px, y, z + dz]), 0.0, approach=hand.approach)
                    for px in xs for z in zs for dz in (0.0, TRAY_LIFT))
    return depths, out
