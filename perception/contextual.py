"""Contextual perception: grid views folded into the contextual belief of chapter 4.

The ``contextual`` pipeline keeps a :class:`~bt_clutter.beliefs.search_state.SearchState`
(cells free / occupied / unknown, objects with their original cells and
categories, the held object, the task) up to date from each
:class:`~bt_clutter.cooccurrence.view.ContextualView`, then conditions the
context's MRF on it and runs loopy BP (:class:`~bt_clutter.beliefs.contextual.ContextualBelief`:
marginals, P_Y, H(Y)). Every solve starts from uniform messages, so a belief
depends on its evidence only (:class:`~bt_clutter.cooccurrence.solver.Solver`,
which also replaces a non-converged solve by a damped retry or Gibbs).

The result, :class:`ContextualGridBelief`, is also a :class:`GridBelief` (cell
states, visibility, labels) so the grid world's own primitives — the landed
``grid.relocate`` — plan on it unchanged; task nodes use its ``contextual``
part. Categories learnt from the categorizer enter with
:meth:`ContextualGridBelief.with_categories`.

    >>> from bt_clutter.cooccurrence.view import ContextualView
    >>> v = ContextualView(2, 2, frozenset({(0, 1), (1, 1)}), {(0, 0): "obj0"},
    ...                    target_category="Bowls")
    >>> b = contextual_perception(v, None)
    >>> b.unknown_count, b.visible_objects(), round(float(b.contextual.p_y.sum()), 6)
    (1, [(0, 0)], 1.0)
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief, as_contextual
from bt_clutter.beliefs.contextual_frame import ContextualFrame
from bt_clutter.beliefs.contextual_pictures import log_contextual
from bt_clutter.beliefs.search_state import SearchState
from bt_clutter.cooccurrence.context_file import ContextParam, load_context
from bt_clutter.cooccurrence.lbp import DEFAULT_DAMPING, DEFAULT_MAX_ITER, DEFAULT_TOL, LBPSettings
from bt_clutter.cooccurrence.solver import METHODS
from bt_clutter.cooccurrence.view import ContextualView
from bt_clutter.params import Param
from bt_clutter.perception.grid import GridBelief
from bt_clutter.registry import register_perception
from bt_clutter.yamlsrc import SourceFileError

Cell = tuple[int, int]


@dataclass
class ContextualGridBelief(GridBelief):
    """A grid belief (for grid primitives) carrying the contextual belief (for planning)."""

    contextual: ContextualBelief | None = None

    @classmethod
    def wrap(cls, contextual: ContextualBelief, observations: int = 0) -> ContextualGridBelief:
        s = contextual.state
        state = s.status.reshape(s.rows, s.cols).astype(np.int8).copy()
        labels = {s.cell(o.cell): o.label for o in s.objects.values() if o.cell is not None}
        return cls(s.rows, s.cols, state, labels, observations, contextual)

    def with_contextual(self, contextual: ContextualBelief) -> ContextualGridBelief:
        return ContextualGridBelief.wrap(contextual, self.observations)

    def with_categories(self, categories: Mapping[str, str]) -> ContextualGridBelief:
        """The belief after the categorizer said ``label -> category name``."""
        assert self.contextual is not None
        return self.with_contextual(self.contextual.with_categories(categories))

    def log_to(self, recorder: object) -> None:
        if self.contextual is not None:
            log_contextual(self.contextual, recorder)


# The shelf's bridge (voxel belief -> cells) is named, not imported: it pulls in the shelf
# pipeline, which may use open3d, and the grid's path must import neither pybullet nor
# open3d (import-linter holds it). Loaded by name on the first shelf frame, as the plugin
# manifests load modules.
SHELF_BRIDGE = "bt_clutter.perception.contextual_shelf:perceive_contextual_shelf"


def _shelf_bridge() -> Any:
    module, _, name = SHELF_BRIDGE.partition(":")
    return getattr(importlib.import_module(module), name)


def check_with_world(params: Mapping[str, Any], world: str,
                     world_params: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Load-time check: the robot's prior knows every category of the world's context
    (a grid world samples its objects from one; otherwise the first view fails)."""
    if world != "contextual_grid" or "context" not in world_params:
        return []
    try:
        robot, truth = load_context(str(params["context"])), load_context(str(world_params["context"]))
    except (SourceFileError, ValueError):  # reported by the context parameters themselves
        return []
    unknown = [c for c in truth.categories if c not in robot.categories]
    if not unknown:
        return []
    return [("context", f"the prior {str(params['context'])!r} ({', '.join(robot.categories)}) "
                        f"does not know the categories {', '.join(map(repr, unknown))} of the "
                        f"world's context {str(world_params['context'])!r}: give the robot a "
                        "prior over the world's categories")]


def update_state(previous: SearchState | None, view: ContextualView, target_state: int) -> SearchState:
    if previous is None or (previous.rows, previous.cols) != (view.rows, view.cols):
        previous = SearchState.empty(view.rows, view.cols, target_state, view.target_label)
    return previous.observed(view.free, view.objects, view.moved, view.held)


@register_perception(
    "contextual",
    worlds=("contextual_grid", "shelf"),  # the shelf with a context: ContextualFrame
    params={
        "context": ContextParam(str, "default", doc="context file (or shipped name) of the prior"),
        "damping": Param(float, DEFAULT_DAMPING, doc="loopy BP message damping in [0, 1)"),
        "tol": Param(float, DEFAULT_TOL, doc="loopy BP convergence tolerance (log-messages)"),
        "max_iter": Param(int, DEFAULT_MAX_ITER, doc="loopy BP iteration cap"),
        "inference": Param(str, "lbp", doc="lbp, or exact enumeration (grids up to ~10 cells)",
                           choices=METHODS),
        "free_fraction": Param(float, 0.2, doc="shelf: a cell with at most this share of "
                               "hidden voxels is known free", minimum=0.0, maximum=1.0),
    },
    doc="Contextual grid view, or shelf frame (voxel belief -> cells), -> search state + "
        "co-occurrence belief (LBP, P_Y, H(Y)).",
)
def contextual_perception(observation: Any, previous: Any = None, context: str = "default",
                          damping: float = DEFAULT_DAMPING, tol: float = DEFAULT_TOL,
                          max_iter: int = DEFAULT_MAX_ITER, inference: str = "lbp",
                          free_fraction: float = 0.2, rng: np.random.Generator | None = None,
                          **_: Any) -> Any:
    """Fold one view into the belief and re-run inference. ``rng``: the run's perception
    stream, which the shelf pipeline's RANSAC draws from (the grid view draws nothing)."""
    if isinstance(observation, ContextualFrame):  # the shelf (issue 13)
        perceive_contextual_shelf = _shelf_bridge()
        inner = as_contextual(previous)
        model = inner.model if inner is not None else load_context(context)
        return perceive_contextual_shelf(observation, previous, model,
                                         LBPSettings(damping, tol, max_iter), inference,
                                         free_fraction=free_fraction, rng=rng)
    if not isinstance(observation, ContextualView):
        raise TypeError(f"contextual perception needs a ContextualView, got "
                        f"{type(observation).__name__}")
    prev = previous.contextual if isinstance(previous, ContextualGridBelief) else None
    model = prev.model if prev is not None else load_context(context)
    if observation.target_category not in model.categories:
        raise ValueError(f"target category {observation.target_category!r} is not in the "
                         f"context {model.name!r} ({', '.join(model.categories)})")
    target_state = model.state_of(observation.target_category)
    state = update_state(prev.state if prev else None, observation, target_state)
    if prev is not None and (prev.state.rows, prev.state.cols) == (state.rows, state.cols):
        belief = prev.updated(state)
    else:
        belief = ContextualBelief.create(state, model, LBPSettings(damping, tol, max_iter),
                                         method=inference)
    obs = previous.observations + 1 if isinstance(previous, GridBelief) else 1
    return ContextualGridBelief.wrap(belief, obs)


contextual_perception.check_with_world = check_with_world
