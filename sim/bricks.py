"""Duplo-like brick bodies of the tabletop world.

Each :class:`~sim.layout.BrickSpec` becomes one rigid box in a pybullet client:
the footprint and height of its size class (:data:`perception.palette.BRICK_SIZES`),
painted in its palette colour, with a Duplo's mass and friction. Boxes keep
contact cheap (no meshes, no studs)::

    bodies = spawn_bricks(client, [BrickSpec("2x4", "red", 0.5, 0.0, 0.0096)])
    bodies[0].body      # pybullet body id (ground truth: world and tests only)
    bodies[0].label("size")   # "2x4"
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from bt_clutter.domain.duplo import BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.domain.tabletop import TABLE_TOP_Z
from bt_clutter.domain.vectors import Point

# Mass per size class, kg (real Duplo: ~4-6 g for a 2x2, ~8-12 g for a 2x4).
BRICK_MASS = {"2x2": 0.005, "2x4": 0.010}
BRICK_LATERAL_FRICTION = 0.6
BRICK_SPINNING_FRICTION = 0.001
BRICK_ROLLING_FRICTION = 0.0001
BRICK_RESTITUTION = 0.0


@dataclass
class BrickBody:
    """One brick in the simulation: its spec and pybullet body id."""

    index: int  # position in the scene's brick list
    body: int
    spec: BrickSpec

    @property
    def dims(self) -> tuple[float, float, float]:
        """(length, width, height) in metres."""
        return BRICK_SIZES[self.spec.size]

    def label(self, sort_by: str) -> str:
        """The bin this brick truly belongs to when sorting by ``sort_by``."""
        return self.spec.color if sort_by == "color" else self.spec.size

    def pose(self, client: int) -> tuple[np.ndarray, np.ndarray]:
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=client)
        return np.array(pos), np.array(orn)


def _check(spec: BrickSpec) -> None:
    if spec.size not in BRICK_SIZES:
        raise ValueError(f"unknown brick size {spec.size!r} (known: {', '.join(BRICK_SIZES)})")
    if spec.color not in COLORS:
        raise ValueError(f"unknown brick colour {spec.color!r} (known: {', '.join(COLORS)})")


def spawn_bricks(client: int, specs: Sequence[BrickSpec]) -> list[BrickBody]:
    """Create one body per spec, in order (creation order matters for determinism)."""
    collision: dict[str, int] = {}
    visual: dict[tuple[str, str], int] = {}
    bodies: list[BrickBody] = []
    for i, spec in enumerate(specs):
        _check(spec)
        length, width, height = BRICK_SIZES[spec.size]
        half = [length / 2.0, width / 2.0, height / 2.0]
        if spec.size not in collision:
            collision[spec.size] = p.createCollisionShape(p.GEOM_BOX, halfExtents=half,
                                                          physicsClientId=client)
        key = (spec.size, spec.color)
        if key not in visual:
            rgba = [*COLORS[spec.color], 1.0]
            visual[key] = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba,
                                              specularColor=[0.1, 0.1, 0.1],
                                              physicsClientId=client)
        body = p.createMultiBody(
            baseMass=BRICK_MASS[spec.size],
            baseCollisionShapeIndex=collision[spec.size],
            baseVisualShapeIndex=visual[key],
            basePosition=[spec.x, spec.y, TABLE_TOP_Z + spec.z],
            baseOrientation=p.getQuaternionFromEuler([0.0, 0.0, spec.yaw]),
            # A plain rigid body (not a multibody): about twice as fast in piles.
            useMaximalCoordinates=True,
            physicsClientId=client,
        )
        p.changeDynamics(body, -1, lateralFriction=BRICK_LATERAL_FRICTION,
                         spinningFriction=BRICK_SPINNING_FRICTION,
                         rollingFriction=BRICK_ROLLING_FRICTION, restitution=BRICK_RESTITUTION,
                         linearDamping=0.04, angularDamping=0.04,
                         activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,
                         physicsClientId=client)
        bodies.append(BrickBody(i, body, spec))
    return bodies


def yaw_of(orn: Point) -> float:
    """Rotation about Z of a quaternion, radians."""
    x, y, z, w = (float(v) for v in orn)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
