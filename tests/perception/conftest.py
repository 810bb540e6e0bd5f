"""Shared helpers: tiny settled pybullet scenes perceived by the tabletop pipeline."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from bt_clutter.beliefs.table import TableBelief
from bt_clutter.domain.duplo import BrickSpec
from bt_clutter.perception.tabletop import run_pipeline, tabletop_params
from bt_clutter.sim.tabletop import TabletopWorld


def perceive_scene(bricks: Sequence[BrickSpec], **params) -> TableBelief:
    with TabletopWorld(bricks) as world:
        return run_pipeline(world.observe(), tabletop_params(**params),
                            rng=np.random.default_rng(0))


@pytest.fixture()
def perceive():
    return perceive_scene
