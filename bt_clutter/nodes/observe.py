"""``observe``: read the world's sensors and update the belief through perception.

    - observe: {pipeline: tabletop}

The pipeline (registered with ``register_perception``) is the only place raw
sensor data becomes a belief; everything downstream decides from the belief.
Each observation hands the pipeline the next generator of the run's ``perception``
stream as ``rng`` (:mod:`bt_clutter.seeds`), whatever it samples (the plane RANSAC).
"""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.registry import register_node


@register_node(
    "observe",
    params={"pipeline": Param(str, doc="perception pipeline (see `bt-clutter nodes`)")},
    reads=(),
    writes=("belief",),
    open_params=True,
    doc="Observe the world and run a perception pipeline; writes `belief`.",
)
class Observe(Node):
    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        entry = ctx.run.registry.get("perception", params["pipeline"])
        if entry is None:  # the loader reports this with a position first
            raise ValueError(f"unknown perception pipeline {params['pipeline']!r}")
        self.pipeline = entry.target
        self.pipeline_params = {k: v for k, v in params.items() if k != "pipeline"}

    @staticmethod
    def display_name(params: dict[str, Any]) -> str:
        return f"observe:{params.get('pipeline')}"

    def update(self) -> Status:
        world = self.ctx.world
        if world is None:
            return self.fail("no world to observe")
        observation = world.observe()
        previous = self.read("belief", None)
        belief = self.pipeline(observation, previous, rng=self.ctx.streams.perception(),
                               **self.pipeline_params)
        self.write("belief", belief)
        recorder = self.ctx.recorder
        if recorder.enabled:
            world.log_to(recorder)
            log = getattr(belief, "log_to", None)
            if callable(log):
                log(recorder)
        return Status.SUCCESS
