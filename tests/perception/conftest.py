"""Shared helpers: tiny settled pybullet scenes perceived by the tabletop pipeline."""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from perception.evaluate import StandaloneScene
from perception.tabletop import run_pipeline
from perception.types import TableBelief
from sim.layout import BrickSpec


def perceive_scene(bricks: Sequence[BrickSpec], **params) -> TableBelief:
    with StandaloneScene(bricks, settle_steps=60) as scene:
        return run_pipeline(scene.render(), params)


@pytest.fixture()
def perceive():
    return perceive_scene
