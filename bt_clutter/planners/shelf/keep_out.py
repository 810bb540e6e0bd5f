"""What a place keeps out of under every rule set, the last resort's included: the parts
of the shelf the search has learned it needs (issue 23, item 2).

:meth:`~bt_clutter.planners.shelf.moves.MoveSampling._spoils` tests a place against
another object's front face and grasp path; this module adds the two things a noisy
camera and a push-only object need besides:

* **sight margin**: a place hides an object's face already when it comes within
  ``sight_margin`` of the lines of sight to its edges. A structured-light camera loses
  a strip beside every foreground edge (projector shadow, edge dropout), so a box placed
  just clear of a neighbour's sight lines still hides that neighbour's edge: perceived
  narrower, a 9 cm pot looked graspable, and the place stood in its new grasp path
  (7 objects behind two, scene 3);
* **push room**: an object too wide to grasp is moved only by a sideways push, so its
  push paths are its grasp paths: the strip it would slide into, the strip's front that
  must be seen free, and the turned hand's path beside it. A place in front of that
  strip shadowed it, and the box that hid the target could never be pushed again
  (7 objects behind two, scene 2).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from bt_clutter.beliefs.shelf import ObjectBox
from bt_clutter.domain.shelf import FrontHand
from bt_clutter.geometry.shelf import push_front, rects_overlap, segments_hit_boxes

# MoveSampling._push_with: (object, hand, sign, dy, strip) -> (reach ok, footprints)
PushWith = Callable[[ObjectBox, FrontHand, np.ndarray, np.ndarray, np.ndarray],
                    tuple[np.ndarray, np.ndarray]]
EDGE_INSET = 0.002  # face points this near the face's edges (inside, off the box's own faces)


def edge_face(o: ObjectBox) -> np.ndarray:
    """Points on the box's front face out to (``EDGE_INSET`` from) its edges: a 5 x 5 grid."""
    ys = np.linspace(o.lo[1] + EDGE_INSET, o.hi[1] - EDGE_INSET, 5)
    zs = np.linspace(o.lo[2] + EDGE_INSET, o.hi[2] - EDGE_INSET, 5)
    gy, gz = np.meshgrid(ys, zs, indexing="ij")
    return np.stack([np.full(gy.size, o.lo[0] - 1e-3), gy.ravel(), gz.ravel()], axis=1)


def grown(lo: np.ndarray, hi: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The boxes ``lo..hi`` grown sideways and upwards by ``margin`` (the strip a depth camera
    loses beside a foreground edge: seen from the front, only width and top matter)."""
    g = np.array([0.0, margin, 0.0])
    return lo - g, hi + g + np.array([0.0, 0.0, margin])


def hides(eye: np.ndarray, points: np.ndarray, lo: np.ndarray, hi: np.ndarray,
          margin: float) -> np.ndarray:
    """(n,) bool: a box of ``lo..hi`` (n, 3), grown by ``margin``, meets a line of sight to
    one of ``points``."""
    if len(lo) == 0 or len(points) == 0:
        return np.zeros(len(lo), dtype=bool)
    glo, ghi = grown(lo, hi, margin)
    result: np.ndarray = np.asarray(segments_hit_boxes(eye, points, glo, ghi).any(axis=0), dtype=bool)
    return result


def push_room(o: ObjectBox, hand: FrontHand, min_push: float, clearance: float,
              support_z: float, cell: float, push_with: PushWith,
              ) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per push direction of the push-only box ``o``: the footprints its shortest push needs
    clear (the strip it slides into, the turned hand's fingers, housing and wrist) and
    points on the strip's front that must stay in sight (its free-space test,
    :func:`~bt_clutter.geometry.shelf.push_front`), at two heights. ``push_with``:
    :meth:`MoveSampling._push_with` of the problem."""
    out = []
    for s in (1.0, -1.0):
        sign = np.array([s])
        dy = sign * min_push
        lo_y = o.hi[1] if s > 0 else o.lo[1] - min_push - clearance
        hi_y = o.hi[1] + min_push + clearance if s > 0 else o.lo[1]
        strip = np.array([[o.lo[0] - clearance, lo_y, o.hi[0] + clearance, hi_y]])
        _, rects = push_with(o, hand, sign, dy, strip)
        rr = rects[0]
        rr = rr[(rr[:, 2] > rr[:, 0]) & (rr[:, 3] > rr[:, 1])]
        front = push_front(strip, o, sign, cell)[0]
        xs = np.linspace(front[0], max(front[0], front[2]), 3)
        ys = np.linspace(front[1], max(front[1], front[3]), 3)
        gx, gy, gz = np.meshgrid(xs, ys, support_z + np.array([0.01, 0.05]), indexing="ij")
        out.append((rr, np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)))
    return out


def spoils_push_room(eye: np.ndarray, room: Sequence[tuple[np.ndarray, np.ndarray]],
                     lo: np.ndarray, hi: np.ndarray, rects: np.ndarray,
                     margin: float) -> np.ndarray:
    """(n,) bool: the boxes ``lo..hi`` (footprints ``rects``) stand in, or hide the front of,
    a push direction of ``room`` (:func:`push_room`)."""
    out = np.zeros(len(lo), dtype=bool)
    for footprints, points in room:
        if len(footprints):
            out |= np.asarray(rects_overlap(rects, footprints).any(axis=1), dtype=bool)
        out |= np.asarray(hides(eye, points, lo, hi, margin), dtype=bool)
    return out
