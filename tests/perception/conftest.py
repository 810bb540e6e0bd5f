"""Shared helpers: tiny settled pybullet scenes perceived by the tabletop pipeline."""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from bt_clutter.domain.duplo import BrickSpec
from bt_clutter.perception.evaluate import StandaloneScene
from bt_clutter.perception.tabletop import run_pipeline
from bt_clutter.perception.types import TableBelief


def perceive_scene(bricks: Sequence[BrickSpec], **params) -> TableBelief:
    with StandaloneScene(bricks, settle_steps=60) as scene:
        return run_pipeline(scene.render(), params)


@pytest.fixture()
def perceive():
    return perceive_scene
