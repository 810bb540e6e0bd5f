"""Blackboard values are recorded as readable structures, compared by value."""

from __future__ import annotations

import numpy as np

from bt_clutter.beliefs.table import Brick, Region, RegionState
from bt_clutter.values import as_text, fingerprint, structured


def brick() -> Brick:
    points = np.random.default_rng(0).random((400, 3))
    return Brick(id=3, region=1, points=points, colors=points.copy(),
                 centroid=np.array([0.512345, -0.1, 0.0096]), yaw=0.5,
                 extent=np.array([0.0636, 0.0318, 0.0192]), top_z=0.0192, color="red",
                 size="2x4", neighbours=2)


def test_a_brick_shows_its_pose_colour_and_size():
    data = structured(brick())
    assert data["type"] == "Brick"
    assert data["centroid"] == [0.5123, -0.1, 0.0096] and data["yaw"] == 0.5
    assert (data["color"], data["size"], data["neighbours"]) == ("red", "2x4", 2)
    assert data["points"] == {"array": [400, 3], "dtype": "float64"}  # not dumped
    assert "red" in as_text([brick()]) and "<Brick>" not in as_text([brick()])


def test_a_region_shows_its_box_state_and_bricks():
    region = Region(id=1, state=RegionState.PILED, brick_ids=[3, 4, 5],
                    bbox_min=np.array([0.4, -0.1, 0.0]), bbox_max=np.array([0.5, 0.0, 0.05]),
                    points=np.zeros((500, 3)))
    data = structured(region)
    assert (data["state"], data["brick_ids"]) == ("piled", [3, 4, 5])
    assert data["bbox_min"] == [0.4, -0.1, 0.0] and data["bbox_max"] == [0.5, 0.0, 0.05]


def test_fingerprints_change_with_the_value_not_the_object():
    items = [1, 2]
    before = fingerprint(items)
    items.append(3)
    assert fingerprint(items) != before
    b = brick()
    before = fingerprint(b)
    b.points[0, 0] += 1e-3  # a large array changed in place
    assert fingerprint(b) != before
    assert fingerprint([1.0, 2.0]) == fingerprint([1.0, 2.0])
