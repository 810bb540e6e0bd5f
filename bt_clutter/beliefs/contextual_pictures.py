"""Pictures of a contextual belief, as thesis Fig. 4.5 shows a search.

* :func:`knowledge_image` — the grid as the robot knows it: unknown cells black,
  visible cells white, known but hidden cells grey; objects inside, in their
  category's colour once categorized, the target in gold;
* :func:`heat_image` — P_Y (or any per-cell value) as a heat map;
* :func:`action_image` — the knowledge image with an action drawn on it;
* :func:`log_contextual` — all of it, plus H(Y), to a recording.

Images are RGB arrays with the back row on top (the camera at the bottom).

    >>> heat_image(np.array([0.0, 1.0]), 1, 2).shape
    (24, 48, 3)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.search_state import CellStatus

PIXELS = 24
CATEGORY_COLORS = [(214, 39, 40), (31, 119, 180), (44, 160, 44), (255, 127, 14), (148, 103, 189),
                   (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]
UNKNOWN = (20, 20, 20)
VISIBLE = (250, 250, 250)
HIDDEN = (150, 150, 150)
UNCATEGORIZED = (90, 90, 110)
TARGET = (255, 215, 0)
ACTION_COLORS = {"categorize": (0, 190, 255), "relocate": (0, 200, 0), "remove": (230, 0, 230),
                 "replace": (0, 120, 255)}


def _block(img: np.ndarray, r: int, c: int, rows: int, color: tuple[int, ...], inset: int = 0) -> None:
    y0, x0 = (rows - 1 - r) * PIXELS + inset, c * PIXELS + inset
    img[y0:y0 + PIXELS - 2 * inset, x0:x0 + PIXELS - 2 * inset] = color


def knowledge_image(belief: ContextualBelief) -> np.ndarray:
    """The grid as the robot knows it, back row on top (Fig. 4.5b): unknown black,
    visible white, known but hidden grey; objects drawn inside, in their category's
    colour once categorized; the target outlined."""
    s = belief.state
    img = np.zeros((s.rows * PIXELS, s.cols * PIXELS, 3), dtype=np.uint8)
    for i in range(s.n_cells):
        r, c = s.cell(i)
        st = s.status[i]
        base = UNKNOWN if st == CellStatus.UNKNOWN else VISIBLE if s.is_visible(i) else HIDDEN
        _block(img, r, c, s.rows, base, 1)
        o = s.object_at(i)
        if o is not None:
            color = UNCATEGORIZED if o.category is None else \
                CATEGORY_COLORS[(o.category - 1) % len(CATEGORY_COLORS)]
            _block(img, r, c, s.rows, color, 5)
            if o.label == s.target_label:
                _block(img, r, c, s.rows, TARGET, 9)
    return img


def heat_image(values: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """A per-cell heat map (back row on top), black (0) to yellow (max)."""
    v = np.asarray(values, dtype=float).reshape(rows, cols)[::-1]
    top = float(v.max()) if v.size and v.max() > 0 else 1.0
    t = np.clip(v / top, 0.0, 1.0)
    rgb = np.stack([255 * np.clip(2 * t, 0, 1), 255 * np.clip(2 * t - 1, 0, 1),
                    60 * (1 - t)], axis=-1).astype(np.uint8)
    return np.kron(rgb, np.ones((PIXELS, PIXELS, 1), dtype=np.uint8))


def log_contextual(belief: ContextualBelief, recorder: Any) -> None:
    """Fig. 4.5 per tick: known grid, P_Y heat map, H(Y) and search counters."""
    if not getattr(recorder, "enabled", False):
        return
    s = belief.state
    recorder.image("world/belief/grid", knowledge_image(belief))
    recorder.image("world/belief/p_y", heat_image(belief.p_y, s.rows, s.cols))
    recorder.scalar("metrics/entropy_y", belief.entropy)
    recorder.scalar("metrics/p_y_max", float(belief.p_y.max()) if belief.p_y.size else 0.0)
    recorder.scalar("metrics/belief_unknown_cells", s.unknown_count)
    recorder.scalar("metrics/categorized",
                    sum(o.category is not None for o in s.objects.values()))
    recorder.text("world/belief/text", s.render())
    # What the solver had to do (docs/contextual-accuracy.md): every fallback is visible.
    for key, value in belief.solver.stats.as_metrics().items():
        recorder.scalar(f"metrics/{key}", value)
    solve = belief.inference.solve
    recorder.text("world/belief/inference", f"belief from {solve.describe()}",
                  level="WARN" if solve.fallback else "INFO")


def _outline(img: np.ndarray, r: int, c: int, rows: int, color: tuple[int, ...], width: int = 3
             ) -> None:
    y0, x0 = (rows - 1 - r) * PIXELS, c * PIXELS
    img[y0:y0 + width, x0:x0 + PIXELS] = color
    img[y0 + PIXELS - width:y0 + PIXELS, x0:x0 + PIXELS] = color
    img[y0:y0 + PIXELS, x0:x0 + width] = color
    img[y0:y0 + PIXELS, x0 + PIXELS - width:x0 + PIXELS] = color


def action_image(belief: ContextualBelief, kind: str, cells: Sequence[int]) -> np.ndarray:
    """The knowledge image with the action's cells outlined (source thick, destination thin)."""
    s = belief.state
    img = knowledge_image(belief)
    color = ACTION_COLORS.get(kind, (255, 0, 0))
    for k, i in enumerate(cells):
        r, c = s.cell(i)
        _outline(img, r, c, s.rows, color, 4 if k == 0 or kind == "categorize" else 2)
    return img
