"""Predicting pickability after a push: the tabletop belief through the 2-D push model.

Wiring between layers (tasks may import them all): the belief's bricks become
push-model bodies (:func:`bodies_of`: known footprints at the perceived
poses, their points along), the model moves them, and perception's grasp test
(:func:`bt_clutter.perception.grasp.pickable_bricks`) runs on the moved points
(:func:`belief_after`) -- the cloud the camera would see if the model were
right, minus whatever the push uncovers::

    bodies = bodies_of(belief)
    after = simulate(bodies, pushes)
    outcome = evaluate(bodies, after, pickable_after(belief, robot.gripper), lo=..., hi=...)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES
from bt_clutter.domain.gripper import GripperGeometry
from bt_clutter.perception.grasp import pickable_bricks
from bt_clutter.perception.types import Brick, TableBelief
from bt_clutter.planners.push_model import Body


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


def _moved_brick(brick: Brick, body: Body) -> Brick:
    before = np.asarray(brick.centroid, float)
    shift = np.array([body.xy[0] - before[0], body.xy[1] - before[1],
                      body.top - float(brick.top_z)])
    return replace(brick, points=body.points, centroid=before + shift,
                   top_z=float(body.top),
                   bbox_min=np.asarray(brick.bbox_min, float) + shift,
                   bbox_max=np.asarray(brick.bbox_max, float) + shift)


def belief_after(belief: TableBelief, bodies: Sequence[Body]) -> TableBelief:
    """The belief with every brick where ``bodies`` put it (points of no brick stay)."""
    by_id = {b.id: b for b in bodies}
    bricks = [_moved_brick(b, by_id[b.id]) if b.id in by_id else b for b in belief.bricks]
    cloud = np.asarray(belief.cloud, float).reshape(-1, 3)
    owned = np.zeros(len(cloud), dtype=bool)
    if len(cloud):
        from scipy.spatial import cKDTree

        tree = cKDTree(cloud)
        for b in belief.bricks:
            pts = np.asarray(b.points, float).reshape(-1, 3)
            if len(pts):
                d, idx = tree.query(pts, k=1)
                owned[idx[d < 1e-9]] = True
    parts = [cloud[~owned]] + [np.asarray(b.points, float).reshape(-1, 3) for b in bricks]
    return replace(belief, bricks=bricks, cloud=np.concatenate(parts))


def pickable_after(belief: TableBelief, gripper: GripperGeometry,
                   **grasp_options: object) -> Callable[[Sequence[Body]], set[int]]:
    """The push model's pickability test: brick ids with a feasible grasp once the bricks
    stand where the bodies say."""
    def pickable(bodies: Sequence[Body]) -> set[int]:
        return set(pickable_bricks(belief_after(belief, bodies), gripper, **grasp_options))  # type: ignore[arg-type]

    return pickable
