"""Can a context's prior produce the world asked of it? A fast check before sampling.

The world sampler (:func:`bt_clutter.sim.contextual_grid.sample_spec`) runs up to
50 Gibbs chains of 2,000 sweeps looking for a state with the requested number of
objects. A prior whose potentials keep the grid sparse (``high`` below ``low``,
one category, free potentials above every object level) never gets there, and
the sampler used to say so only after half a minute. A short pilot run of the
same chain says it in a fraction of a second: how many objects the prior puts on
the grid. A request far outside what the pilot saw is refused with that figure.

The pilot is seeded (the same answer every time) and the margin is generous
(:data:`MARGIN_SD` standard deviations and at least :data:`MARGIN_OBJECTS`
objects beyond the pilot's extremes), so a request the sampler could meet is
not refused; one that is refused would need a chain many standard deviations
away from the prior's typical states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bt_clutter.cooccurrence.gibbs import GibbsChain
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import grid_mrf

PILOT_CHAINS = 4
PILOT_BURN_IN = 50
PILOT_SAMPLES = 50  # per chain, 2 sweeps apart
MARGIN_SD = 2.0
MARGIN_OBJECTS = 2


@dataclass(frozen=True)
class ObjectCounts:
    """Object counts of the pilot's samples."""

    low: int
    high: int
    mean: float
    sd: float

    @property
    def margin(self) -> float:
        return max(float(MARGIN_OBJECTS), MARGIN_SD * self.sd)

    def reaches(self, lo: int, hi: int) -> bool:
        """Whether a count in ``lo..hi`` is within reach of the prior's samples."""
        return hi >= self.low - self.margin and lo <= self.high + self.margin


def pilot_counts(model: ContextModel, rows: int, cols: int, seed: int = 0) -> ObjectCounts:
    """Object counts of a short seeded Gibbs run of the grid's prior."""
    mrf = grid_mrf(model, rows, cols)
    rng = np.random.default_rng(seed)
    counts = []
    for _ in range(PILOT_CHAINS):
        chain = GibbsChain(mrf, rng)
        chain.sweep(PILOT_BURN_IN)
        for _ in range(PILOT_SAMPLES):
            counts.append(int(np.count_nonzero(chain.sweep(2))))
    a = np.array(counts)
    return ObjectCounts(int(a.min()), int(a.max()), float(a.mean()), float(a.std()))


_PILOTS: dict[tuple[str, int, int], ObjectCounts] = {}


def _cached(model: ContextModel, rows: int, cols: int) -> ObjectCounts:
    """The pilot of a prior and grid, once per process (a tree loads, then the world
    samples: one pilot). Keyed by the model's repr: every field, and it holds dicts."""
    key = (repr(model), rows, cols)
    if key not in _PILOTS:
        if len(_PILOTS) >= 64:
            _PILOTS.clear()
        _PILOTS[key] = pilot_counts(model, rows, cols)
    return _PILOTS[key]


def infeasible(model: ContextModel, rows: int, cols: int, objects: int | tuple[int, int],
               depth: int | None, label: str | None = None) -> str | None:
    """Why the prior cannot produce such a world (None: it can, as far as a pilot tells);
    ``label`` names the context in the message (default: the model's name)."""
    lo, hi = (objects, objects) if isinstance(objects, int) else objects
    if depth is not None and depth >= rows:
        return f"a target at depth {depth} needs more than {rows} rows"
    if depth is not None and hi < depth + 1:
        return f"a target at depth {depth} needs at least {depth + 1} objects"
    counts = _cached(model, rows, cols)
    if counts.reaches(lo, hi):
        return None
    asked = str(lo) if lo == hi else f"{lo}-{hi}"
    hint = ("raise the object levels ('levels') or lower the free potentials ('free')"
            if hi > counts.high else
            "lower the object levels ('levels') or raise the free potentials ('free')")
    return (f"context {label or repr(model.name)} puts {counts.low}-{counts.high} objects (mean "
            f"{counts.mean:.1f}) on a {rows}x{cols} grid in a pilot Gibbs run; {asked} objects "
            f"are out of its reach: {hint}")
