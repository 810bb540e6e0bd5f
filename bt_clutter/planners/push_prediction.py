"""Predicting pickability after a push: the tabletop belief through the 2-D push model.

Wiring between layers (tasks may import them all): the belief's bricks become
push-model bodies (:func:`bodies_of`: known footprints at the perceived
poses, their points along), a primitive's plan becomes model pushes
(:func:`pushes_of`), the model moves the bodies, and perception's grasp test
(:func:`bt_clutter.geometry.grasp.pickable_bricks`) runs on the moved points
(:func:`belief_after`) -- the cloud the camera would see if the model were
right, minus whatever the push uncovers::

    predictor = PushPredictor(belief, PANDA_HAND)
    outcome = predictor.predict(pushes_of(spread.plan(belief, choice, SpreadParams()), 0.0))
    outcome.pickable, outcome.out_of_reach
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from typing import Any, Protocol

import numpy as np
from scipy.spatial import cKDTree

from bt_clutter.beliefs.table import Brick, TableBelief
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES
from bt_clutter.domain.gripper import GripperGeometry
from bt_clutter.domain.tabletop import PUSH_RADIUS, WORK_AREA_MAX, WORK_AREA_MIN
from bt_clutter.geometry.grasp import pickable_bricks
from bt_clutter.geometry.push_model import Body, Outcome, Push, evaluate, rect_gaps, simulate

# A brick farther than this from every moved brick keeps its grasp verdict (m): the
# fingers reach 5 cm from a brick's centre, a neighbour's footprint 3.2 cm more.
AFFECTED_RADIUS = 0.1
# Footprints closer than this touch, for counting contacts after a push (m).
TOUCH_GAP = 0.003


def bodies_of(belief: TableBelief) -> list[Body]:
    """One body per perceived brick: its size class's footprint at its perceived pose."""
    table_z = float(belief.table_z)
    out = []
    for b in belief.bricks:
        length, width, _ = BRICK_SIZES.get(b.size, BRICK_SIZES["2x2"])
        # A merged "brick" (several same-coloured bricks) keeps its measured extent.
        half = np.maximum(np.array([length, width]), np.asarray(b.extent[:2], float)) / 2.0
        top = float(b.top_z)
        out.append(Body(b.id, np.asarray(b.centroid, float)[:2].copy(), float(b.yaw), half,
                        max(table_z, top - BRICK_HEIGHT), top,
                        np.asarray(b.points, float).reshape(-1, 3)))
    return out


class PredictablePlan(Protocol):
    """A plan the push model can predict (``tabletop.spread``'s and ``tabletop.tumble``'s):
    its hand paths as model pushes."""

    def model_pushes(self, fingertip_below_target: float) -> list[Push]: ...


def pushes_of(plan: PredictablePlan, fingertip_below_target: float) -> list[Push]:
    """Model pushes of a spread or tumble plan (grasp-target paths)."""
    return plan.model_pushes(fingertip_below_target)


def _moved_brick(brick: Brick, body: Body) -> Brick:
    before = np.asarray(brick.centroid, float)
    shift = np.array([body.xy[0] - before[0], body.xy[1] - before[1],
                      body.top - float(brick.top_z)])
    return replace(brick, points=body.points, centroid=before + shift,
                   top_z=float(body.top),
                   bbox_min=np.asarray(brick.bbox_min, float) + shift,
                   bbox_max=np.asarray(brick.bbox_max, float) + shift)


def unowned_points(belief: TableBelief) -> np.ndarray:
    """Cloud points of no brick (fragments): they stay where they are."""
    cloud = np.asarray(belief.cloud, float).reshape(-1, 3)
    owned = np.zeros(len(cloud), dtype=bool)
    if len(cloud):
        tree = cKDTree(cloud)
        for b in belief.bricks:
            pts = np.asarray(b.points, float).reshape(-1, 3)
            if len(pts):
                d, idx = tree.query(pts, k=1)
                owned[idx[d < 1e-9]] = True
    return cloud[~owned]


def belief_after(belief: TableBelief, bodies: Sequence[Body],
                 fragments: np.ndarray | None = None) -> TableBelief:
    """The belief with every brick where ``bodies`` put it (points of no brick stay)."""
    by_id = {b.id: b for b in bodies}
    bricks = [_moved_brick(b, by_id[b.id]) if b.id in by_id else b for b in belief.bricks]
    rest = unowned_points(belief) if fragments is None else fragments
    parts = [rest] + [np.asarray(b.points, float).reshape(-1, 3) for b in bricks]
    return replace(belief, bricks=bricks, cloud=np.concatenate(parts))


def contacts(bodies: Sequence[Body], gap: float = TOUCH_GAP) -> int:
    """Pairs of bodies touching at overlapping heights."""
    if len(bodies) < 2:
        return 0
    xy = np.array([b.xy for b in bodies])
    yaw = np.array([b.yaw for b in bodies])
    half = np.array([b.half for b in bodies])
    lo = np.array([b.bottom for b in bodies])
    hi = np.array([b.top for b in bodies])
    g = rect_gaps(xy[:, None], yaw[:, None], half[:, None], xy[None], yaw[None], half[None])
    z = (np.minimum(hi[:, None], hi[None]) - np.maximum(lo[:, None], lo[None])) > 0.002
    touching = (g < gap) & z
    return int(np.triu(touching, 1).sum())


class PushPredictor:
    """Predicts what candidate pushes do to one belief (caches what they share)."""

    def __init__(self, belief: TableBelief, gripper: GripperGeometry,
                 baseline: Iterable[int] | None = None, **grasp_options: Any) -> None:
        self.belief = belief
        self.gripper = gripper
        self.options = grasp_options
        self.bodies = bodies_of(belief)
        self.fragments = unowned_points(belief)
        self.baseline = (set(baseline) if baseline is not None
                         else set(pickable_bricks(belief, gripper, **grasp_options)))

    def pickable(self, bodies: Sequence[Body]) -> set[int]:
        """Pickable bricks once the bricks stand where ``bodies`` say: bricks near a moved
        one are checked again, the others keep their verdict."""
        before = {b.id: b for b in self.bodies}
        moved = [b for b in bodies if np.linalg.norm(b.xy - before[b.id].xy) > 1e-6
                 or abs(b.bottom - before[b.id].bottom) > 1e-6]
        if not moved:
            return set(self.baseline)
        spots = np.array([b.xy for b in moved] + [before[b.id].xy for b in moved])
        near = {b.id for b in bodies
                if float(np.min(np.linalg.norm(spots - b.xy, axis=1))) <= AFFECTED_RADIUS}
        checked = set(pickable_bricks(belief_after(self.belief, bodies, self.fragments),
                                      self.gripper, only=near, **self.options))
        return (self.baseline - near) | checked

    def predict(self, pushes: Sequence[Push]) -> tuple[Outcome, int]:
        """Outcome of ``pushes`` (model) and the contacts left after them."""
        after = simulate(self.bodies, pushes, table_z=float(self.belief.table_z))
        outcome = evaluate(self.bodies, after, self.pickable, lo=WORK_AREA_MIN,
                           hi=WORK_AREA_MAX, radius=PUSH_RADIUS)
        return outcome, contacts(after)


def pickable_after(belief: TableBelief, gripper: GripperGeometry,
                   **grasp_options: Any) -> Callable[[Sequence[Body]], set[int]]:
    """The push model's pickability test: brick ids with a feasible grasp once the bricks
    stand where the bodies say."""
    return PushPredictor(belief, gripper, **grasp_options).pickable
