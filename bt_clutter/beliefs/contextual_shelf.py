"""The contextual belief on the shelf: the shelf belief, the contextual belief and object tracks.

Made by :mod:`bt_clutter.perception.contextual_shelf` from each camera frame of
a contextual search on the shelf; read by the planners and task nodes through
its ``contextual`` part (:func:`bt_clutter.beliefs.contextual.as_contextual`)
and by the shelf's contextual primitives (``shelf.categorize``,
``shelf.relocate``, ``shelf.remove``, ``shelf.replace``) through the rest. A
module of its own so that primitives can name the type without importing the
perception pipeline.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.contextual_pictures import (
    CATEGORY_COLORS,
    TARGET,
    UNCATEGORIZED,
    UNKNOWN,
    VISIBLE,
    log_contextual,
)
from bt_clutter.beliefs.search_state import CellStatus, SearchState
from bt_clutter.beliefs.shelf import ObjectBox, ShelfBelief
from bt_clutter.domain.front_cells import FrontCells


@dataclass(frozen=True)
class ObjectFeatures:
    """What the camera shows of one object: the categorizer's input."""

    color: tuple[float, float, float]  # mean RGB in [0, 1]
    width: float  # extent across the view (y), m
    height: float  # top above the support, m
    roundness: float  # sagitta of the front profile over its half width, m (cylinders ~r/2)
    points: int

    def vector(self) -> np.ndarray:
        return np.array([*self.color, self.width, self.height, self.roundness])


@dataclass(frozen=True)
class Track:
    label: str
    xy: tuple[float, float]
    features: ObjectFeatures


@dataclass(frozen=True)
class ContextualShelfBelief:
    """The shelf belief (for the shelf primitives) with the contextual belief (for planning)."""

    shelf: ShelfBelief
    contextual: ContextualBelief
    cells: FrontCells
    boxes: Mapping[str, ObjectBox]  # label -> perceived box now (visible objects)
    tracks: Mapping[str, Track]  # every labelled object, where last seen
    level_rows: int  # depth rows the level hand grasps from (the frame's); deeper: pitched
    held: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)  # label -> tray record
    hidden_fraction: tuple[float, ...] = ()  # per cell, for the recording and tests
    observations: int = 0
    next_label: int = 0

    @property
    def state(self) -> SearchState:
        return self.contextual.state

    def features(self, label: str) -> ObjectFeatures:
        return self.tracks[label].features

    def with_contextual(self, contextual: ContextualBelief) -> ContextualShelfBelief:
        return replace(self, contextual=contextual)

    def with_categories(self, categories: Mapping[str, str]) -> ContextualShelfBelief:
        """The belief after the categorizer said ``label -> category name``."""
        return self.with_contextual(self.contextual.with_categories(categories))

    def log_to(self, recorder: Any) -> None:
        """The shelf belief (cloud, support, boxes, voxels) and the contextual one (the
        cells as the robot knows them, P_Y, H(Y))."""
        self.shelf.log_to(recorder)
        log_contextual(self.contextual, recorder)
        if getattr(recorder, "enabled", False):
            self.log_cells(recorder)

    def log_cells(self, recorder: Any) -> None:
        """The MRF cells on the shelf, flat boxes on the support coloured by what the
        robot knows: unknown dark, free white, an object grey, categorized in its
        category's colour, the target gold."""
        state, cells = self.state, self.cells
        centers, halves, labels, colors = [], [], [], []
        for i in range(state.n_cells):
            r, c = state.cell(i)
            x0, x1 = cells.row_band(r)
            y0, y1 = cells.column_span(c, (x0 + x1) / 2.0)
            centers.append([(x0 + x1) / 2.0, (y0 + y1) / 2.0, self.shelf.support_z + 0.002])
            halves.append([(x1 - x0) / 2.0 - 0.003, (y1 - y0) / 2.0 - 0.003, 0.002])
            o = state.object_at(i)
            if state.status[i] == CellStatus.UNKNOWN:
                color, text = UNKNOWN, "unknown"
            elif state.status[i] == CellStatus.FREE:
                color, text = VISIBLE, "free"
            elif o is not None and o.label == state.target_label:
                color, text = TARGET, "target"
            elif o is not None and o.category is not None:
                color = CATEGORY_COLORS[(o.category - 1) % len(CATEGORY_COLORS)]
                text = f"{o.label}: {self.contextual.model.category_of(o.category)}"
            else:
                color, text = UNCATEGORIZED, o.label if o is not None else "occupied"
            labels.append(f"[{r}, {c}] {text}")
            colors.append(color)
        recorder.boxes("world/belief/cells", np.array(centers), np.array(halves), labels=labels,
                       colors=np.array(colors, dtype=np.uint8))
