"""``observe``: read the world's sensors and update the belief through perception.

    - observe: {pipeline: tabletop}

The pipeline (registered with ``register_perception``) is the only place raw
sensor data becomes a belief; everything downstream decides from the belief.
At load time the node's ``on_load`` hook looks the pipeline up, checks that it
reads the observations of the tree's world (a pipeline declares its ``worlds``)
and checks the other parameters against the pipeline's.
Each observation hands the pipeline the next generator of the run's ``perception``
stream as ``rng`` (:mod:`bt_clutter.seeds`), whatever it samples (the plane RANSAC).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from py_trees.common import Status

from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.registry import register_node

if TYPE_CHECKING:
    from bt_clutter.loading.hooks import NodeLoad


def check_pipeline(load: NodeLoad) -> None:
    """Load hook: the pipeline exists, perceives the tree's world, and takes the
    node's other parameters (checked against its ``params``, defaults filled)."""
    pipeline = load.params.get("pipeline")
    if not isinstance(pipeline, str):
        return
    entry = load.lookup("perception", pipeline, load.value("pipeline"))
    if entry is None:
        return
    world = load.world
    if entry.worlds and world is not None and world.name not in entry.worlds:
        accepted = ", ".join(repr(w) for w in entry.worlds)
        plural = "s" if len(entry.worlds) > 1 else ""
        load.problem(load.value("pipeline"),
                     f"perception pipeline {pipeline!r} reads the observations of world{plural} "
                     f"{accepted} only, not those of {world.describe()}; observe with a "
                     f"pipeline of that world (see `bt-clutter nodes --kind perception`)")
    load.check_extra_params(entry.params, f"perception pipeline {pipeline!r}")
    check_world = getattr(entry.target, "check_with_world", None)
    if callable(check_world) and world is not None and world.name in (entry.worlds or ()):
        for key, message in check_world(load.params, world.name, world.params):
            load.problem(load.value(key), f"perception pipeline {pipeline!r}: {message}")


@register_node(
    "observe",
    params={"pipeline": Param(str, doc="perception pipeline (see `bt-clutter nodes`)")},
    reads=(),
    writes=("belief",),
    open_params=True,
    on_load=check_pipeline,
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
        belief = self.pipeline(observation, previous, rng=self.ctx.run.streams.perception(),
                               **self.pipeline_params)
        self.write("belief", belief)
        recorder = self.ctx.recorder
        if recorder.enabled:
            world.log_to(recorder)
            log = getattr(belief, "log_to", None)
            if callable(log):
                log(recorder)
        return Status.SUCCESS
