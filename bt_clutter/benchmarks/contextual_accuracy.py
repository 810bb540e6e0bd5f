"""How far loopy BP is from exact inference: the table of ``docs/contextual-accuracy.md``.

``bt-clutter bench contextual --accuracy`` measures, for the shipped contexts
``default`` (2 / 1 / 0.5) and ``thesis-levels`` (4 / 1 / 0.25):

* on 2x3 and 3x3 grids, loopy BP against exact enumeration
  (:mod:`bt_clutter.cooccurrence.exact`);
* on the experiments' 4x5 grid, where enumeration is impossible (6^20
  states), against long Gibbs runs (:func:`~bt_clutter.cooccurrence.gibbs.gibbs_marginals`
  with many chains; their own standard error is printed beside);

each on the evidence a search meets: the **first view** of a sampled world,
after **one categorization** (contextual-SC's first action) and after
**every visible object categorized** (contextual-MC's). For each situation:
how often LBP at the default settings did not converge, what the solver did
then (:class:`~bt_clutter.cooccurrence.solver.Solver`: damped retry, Gibbs),
the largest marginal error and P_Y error of LBP's own output (converged or
not) and of the solver's output (what the planners see).

Worlds are the contextual grid's (:func:`bt_clutter.sim.contextual_grid.sample_spec`,
target depth 1, any object count but a free cell in front), seeded by index:
the table is reproducible.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from bt_clutter.beliefs.search_state import SearchState
from bt_clutter.cooccurrence.context_file import load_context
from bt_clutter.cooccurrence.exact import exact_marginals
from bt_clutter.cooccurrence.gibbs import gibbs_marginals
from bt_clutter.cooccurrence.lbp import loopy_bp
from bt_clutter.cooccurrence.model import ContextModel
from bt_clutter.cooccurrence.mrf import PairwiseMRF, grid_mrf
from bt_clutter.cooccurrence.solver import Solver
from bt_clutter.cooccurrence.target import target_distribution

CONTEXTS = ("default", "thesis-levels")
SITUATIONS = ("first view", "one categorized", "all visible categorized")
GRIDS = ((2, 3, "exact"), (3, 3, "exact"), (4, 5, "gibbs"))


@dataclass
class Cell:
    """One row of the table: a context, a grid, a situation."""

    context: str
    grid: str
    reference: str
    situation: str
    n: int = 0
    nonconverged: int = 0
    retried: int = 0
    gibbs: int = 0
    lbp_err: list[float] = field(default_factory=list)  # largest marginal error, LBP's output
    lbp_py: list[float] = field(default_factory=list)
    solver_err: list[float] = field(default_factory=list)  # ... of the solver's output
    solver_py: list[float] = field(default_factory=list)
    ref_spread: list[float] = field(default_factory=list)
    seconds: float = 0.0


def states(model: ContextModel, rows: int, cols: int, worlds: int, seed: int
           ) -> Iterator[tuple[str, SearchState]]:
    """The search states of ``worlds`` sampled worlds, in the three situations."""
    from bt_clutter.perception.contextual import update_state
    from bt_clutter.sim.contextual_grid import ContextualGridWorld, sample_spec

    for k in range(worlds):
        spec = sample_spec(model, rows, cols, objects=(1, rows * cols - 1), depth=1,
                           seed=seed + 1000 * rows + 100 * cols + k)
        view = ContextualGridWorld(spec, model).observe()
        s = update_state(None, view, model.state_of(spec.target_category))
        yield SITUATIONS[0], s
        visible = s.visible_objects()
        truth = {s.occupants[i]: model.state_of(spec.objects[s.cell(i)].category) for i in visible}
        one = s.with_category(s.occupants[visible[0]], truth[s.occupants[visible[0]]])
        yield SITUATIONS[1], one
        every = s
        for label, q in truth.items():
            every = every.with_category(label, q)
        yield SITUATIONS[2], every


def _py(marg: np.ndarray, s: SearchState) -> np.ndarray:
    return target_distribution(marg, s.target_category, s.unseen())


def reference(mrf: PairwiseMRF, allowed: np.ndarray, how: str, chains: int, sweeps: int
              ) -> tuple[np.ndarray, float]:
    if how == "exact":
        return exact_marginals(mrf, allowed), 0.0
    return gibbs_marginals(mrf, allowed, np.random.default_rng(12345), chains=chains,
                           burn_in=sweeps // 5, sweeps=sweeps)


def measure(worlds: int = 20, big_worlds: int = 6, chains: int = 64, sweeps: int = 1500,
            seed: int = 0, contexts: tuple[str, ...] = CONTEXTS) -> list[Cell]:
    out: list[Cell] = []
    for name in contexts:
        model = load_context(name)
        for rows, cols, how in GRIDS:
            mrf = grid_mrf(model, rows, cols)
            cells = {sit: Cell(name, f"{rows}x{cols}", how, sit) for sit in SITUATIONS}
            n = worlds if how == "exact" else big_worlds
            for sit, s in states(model, rows, cols, n, seed):
                t0 = time.perf_counter()
                c = cells[sit]
                allowed = s.evidence().allowed(mrf.n_vars, mrf.n_states)
                ref, spread = reference(mrf, allowed, how, chains, sweeps)
                raw = loopy_bp(mrf, allowed)
                # the log-domain chain the table describes (its fallbacks follow the raw run);
                # the default batch kernel (lbp_linear) reaches the same fixed points
                solver = Solver(mrf, linear=False)
                solved = solver.solve(s.evidence())
                c.n += 1
                c.nonconverged += int(not raw.converged)
                c.retried += solver.stats.retried
                c.gibbs += solver.stats.gibbs
                ref_py = _py(ref, s)
                c.lbp_err.append(float(np.abs(raw.marginals - ref).max()))
                c.lbp_py.append(float(np.abs(_py(raw.marginals, s) - ref_py).max()))
                c.solver_err.append(float(np.abs(solved.marginals - ref).max()))
                c.solver_py.append(float(np.abs(_py(solved.marginals, s) - ref_py).max()))
                c.ref_spread.append(spread)
                c.seconds += time.perf_counter() - t0
            out += list(cells.values())
    return out


def _f(xs: list[float]) -> str:
    return f"{max(xs):.3f} ({statistics.fmean(xs):.3f})" if xs else "-"


def markdown(cells: list[Cell]) -> str:
    """The accuracy table (largest error over the instances, mean of the per-instance largest
    in brackets)."""
    head = ("| context | grid | against | situation | n | LBP not converged | damped retry "
            "solved | Gibbs | LBP: marginal error | LBP: P_Y error | solver: marginal error "
            "| solver: P_Y error |")
    lines = [head, "|" + "---|" * 12]
    for c in cells:
        ref = "exact" if c.reference == "exact" else \
            f"Gibbs (s.e. {max(c.ref_spread, default=0.0):.3f})"
        lines.append(f"| {c.context} | {c.grid} | {ref} | {c.situation} | {c.n} | "
                     f"{c.nonconverged} | {c.retried} | {c.gibbs} | {_f(c.lbp_err)} | "
                     f"{_f(c.lbp_py)} | {_f(c.solver_err)} | {_f(c.solver_py)} |")
    return "\n".join(lines)


def main(worlds: int, big_worlds: int, chains: int, sweeps: int) -> None:
    t0 = time.perf_counter()
    cells = measure(worlds, big_worlds, chains, sweeps)
    print(f"Loopy BP accuracy (LBP at the default settings: damping 0.3, tol 1e-4, 200 "
          f"iterations; {worlds} worlds per small grid, {big_worlds} on 4x5 against Gibbs with "
          f"{chains} chains x {sweeps} sweeps; {time.perf_counter() - t0:.0f} s)")
    print("Errors: largest absolute difference over cells and states, the largest over the "
          "instances (mean of the per-instance largest in brackets).")
    print(markdown(cells))
