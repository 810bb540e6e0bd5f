"""One same-coloured cluster -> its bricks: the footprint model's steps in order.

    pieces = split_cluster(points, context)   # [] when no footprint fits at all
"""

from __future__ import annotations

import numpy as np

from bt_clutter.perception.regions import radius_components
from bt_clutter.perception.split.cover import cover_group, explained
from bt_clutter.perception.split.fewest import exchange, merge
from bt_clutter.perception.split.members import assign
from bt_clutter.perception.split.shapes import Piece, Rect, SplitParams, outside_distance
from bt_clutter.perception.split.surfaces import levels, plateaus, top_faces


def split_cluster(points: np.ndarray, context: np.ndarray | None = None,
                  params: SplitParams | None = None) -> list[Piece]:
    """The bricks (pieces) of a same-coloured cluster (``points``, world frame): one piece
    when one known footprint explains it, ``[]`` when none fits at all. ``context``: the
    points around it (other objects and the table): lower ones forbid a footprint,
    higher ones may hide part of one. Points farther than ``max_assign`` from every
    piece (stray pixels) belong to none."""
    prm = params or SplitParams()
    pts = np.asarray(points, float).reshape(-1, 3)
    ctx = np.zeros((0, 3)) if context is None else np.asarray(context, float).reshape(-1, 3)
    if len(pts) < prm.min_points:
        return []
    everything = np.concatenate([pts, ctx])
    tops = top_faces(everything, prm)
    top = pts[tops[:len(pts)]]
    labels = levels(top, plateaus(top, prm), prm)
    placed: list[Rect] = []
    # Other objects' top faces: where one shows, no brick of this cluster lies at its height.
    foreign = tops.copy()
    foreign[:len(pts)] = False
    groups = [top[labels == k] for k in range(int(labels.max()) + 1)] if len(labels) else []
    for g, plate in enumerate(sorted(groups, key=lambda g: -float(g[:, 2].max()))):
        cover_group(plate, everything, placed, prm, pts, foreign, group_id=g)
    # Bricks seen only by a sliver of side face (under a brick of another colour)
    # show no top face: what no piece explains yet is covered in a second pass.
    left = pts[~explained(pts, placed, prm)]
    if len(left) >= prm.min_points:
        comp = radius_components(np.c_[left[:, :2], left[:, 2] * prm.link / prm.link_dz * 0.25],
                                 prm.link)
        for k in range(int(comp.max()) + 1):
            group = left[comp == k]
            if placed and len(group) < prm.sliver_points:
                # A few points just beyond a piece are more likely its own edge.
                gap = min(float(outside_distance(group[:, :2], r).min()) for r in placed)
                if gap <= prm.sliver_absorb:
                    continue
            cover_group(group, everything, placed, prm, foreign=foreign,
                         group_id=len(groups) + k)
    if not placed:
        return []
    if prm.merge:
        placed = merge(pts, placed, everything, tops, prm)
    if prm.exchange:
        placed = exchange(pts, placed, everything, tops, prm)
    return assign(pts, placed, prm)
