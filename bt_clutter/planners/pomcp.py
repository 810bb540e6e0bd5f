"""A POMDP peer of the contextual planners: pomdp-py's POMCP on the same prior (planner ``pomcp``).

What a robotics user would pick instead of thesis chapter 4's planners: an online
POMDP solver, POMCP (Silver & Veness 2010) as pomdp-py ships it, used as in its
object-search examples. Everything it plans with is the contextual planners':

* **belief**: ``particles`` joint states of the cells' original contents, Gibbs
  samples (:func:`~bt_clutter.cooccurrence.particles.gibbs_states`) of the same
  MRF the contextual planners run loopy BP on, given the same evidence
  (:meth:`SearchState.evidence`: cells seen free, categorized objects, objects of
  unknown category); each particle's target is one of its unseen cells of the
  target's category, uniformly (a particle with none is dropped; when every
  particle has none, one unseen cell is made the target's category);
* **actions and observations**: :mod:`bt_clutter.planners.pomcp_world`
  (categorize one or every visible object, each visible object's move out of its
  column, replace; a move observes the revealed cells, a categorization the
  categories), refused moves left out;
* **budget**: ``simulations`` POMCP simulations per decision (a count, not a
  wall-clock budget: a time budget would make the choice depend on the machine's
  load). ``docs/results/contextual-pomcp.md`` measures the decision time this
  gives and compares it with contextual-MC at its mean decision time and at 10x.

The tree is rebuilt every decision from fresh particles (the behaviour tree's
``observe`` rebuilds the belief from perception; POMCP's own belief update would
reuse the tree across steps, which the tree's stateless ``plan_search`` does not).

**Determinism.** pomdp-py draws its random numbers from Python's global ``random``
module (``Particles.random`` picks the particle of each simulation with
``random.choice``; its tree, UCB1 and argmax iterate insertion-ordered dicts and
draw nothing). :func:`decide_pomcp` derives one seed from the caller's numpy
Generator, seeds ``random`` with it for the search and restores the previous state
afterwards; the Gibbs particles and the rollout policy draw from their own
generators seeded from it. Actions and observations hash on ints only, so nothing
depends on ``PYTHONHASHSEED``. The same seed and belief give the same decision.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pomdp_py

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.search_state import MoveKey, SearchState
from bt_clutter.cooccurrence.particles import gibbs_states
from bt_clutter.planners import pomcp_world as pw
from bt_clutter.planners.contextual import Action, Decision

KIND_CODES = {"relocate": pw.RELOCATE, "remove": pw.REMOVE, "replace": pw.REPLACE}


@dataclass(frozen=True)
class PomcpSettings:
    """POMCP's knobs (``plan_search``'s ``pomcp_*`` parameters)."""

    simulations: int = 50  # POMCP simulations per decision: the decision-time budget
    particles: int = 64  # Gibbs particles of the root belief
    burn_in: int = 20  # Gibbs sweeps per particle chain
    max_depth: int = 20  # simulation horizon (actions)
    discount: float = 0.95
    exploration: float = 4.0  # UCB1 constant, in moves (rewards are -1 per move)
    categorize_cost: float = 0.1  # reward of a categorize action, in moves

    def __post_init__(self) -> None:
        if self.simulations < 1 or self.particles < 1 or self.burn_in < 0 or self.max_depth < 1:
            raise ValueError(f"POMCP settings out of range: {self}")


class PState(pomdp_py.State):
    """A :class:`~bt_clutter.planners.pomcp_world.Sim` with the step that made it."""

    def __init__(self, sim: pw.Sim, obs: tuple[int, ...] = (), reward: float = 0.0) -> None:
        self.sim = sim
        self.obs = obs
        self.reward = reward
        self._hash = hash(sim.key())

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PState) and self.sim.key() == other.sim.key()

    def __deepcopy__(self, memo: dict[int, Any]) -> PState:
        return self  # immutable: pomdp-py deep-copies the root belief


class PAction(pomdp_py.Action):
    def __init__(self, act: pw.Act) -> None:
        self.act = act

    def __hash__(self) -> int:
        return hash(self.act)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PAction) and self.act == other.act

    def __repr__(self) -> str:
        return f"PAction{self.act}"


class PObservation(pomdp_py.Observation):
    def __init__(self, seen: tuple[int, ...]) -> None:
        self.seen = seen

    def __hash__(self) -> int:
        return hash(self.seen)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PObservation) and self.seen == other.seen


class _Transition(pomdp_py.TransitionModel):
    def __init__(self, grid: pw.Grid) -> None:
        self.grid = grid

    def sample(self, state: PState, action: PAction) -> PState:
        sim, obs, reward = pw.step(self.grid, state.sim, action.act)
        return PState(sim, obs, reward)


class _Observation(pomdp_py.ObservationModel):
    def sample(self, next_state: PState, action: PAction) -> PObservation:
        return PObservation(next_state.obs)


class _Reward(pomdp_py.RewardModel):
    def sample(self, state: PState, action: PAction, next_state: PState) -> float:
        return next_state.reward


class _Policy(pomdp_py.RolloutPolicy):
    def __init__(self, grid: pw.Grid, rng: random.Random) -> None:
        self.grid = grid
        self.rng = rng
        # valid actions and rollout choices per situation (they read only what the robot knows)
        self._cache: dict[tuple[object, ...], tuple[list[PAction], list[PAction]]] = {}

    def _entry(self, s: pw.Sim) -> tuple[list[PAction], list[PAction]]:
        key = (s.at, s.held, s.known, s.cats, s.found)  # a superset of what actions read
        hit = self._cache.get(key)
        if hit is None:
            valid = pw.actions(self.grid, s)
            hit = ([PAction(a) for a in valid],
                   [PAction(a) for a in pw.rollout_moves(self.grid, s, valid)])
            self._cache[key] = hit
        return hit

    def get_all_actions(self, state: PState | None = None, history: Any = None) -> list[PAction]:
        assert state is not None
        return self._entry(state.sim)[0]

    def rollout(self, state: PState, history: Any = None) -> PAction:
        ties = self._entry(state.sim)[1]
        return ties[self.rng.randrange(len(ties))] if len(ties) > 1 else ties[0]


def grid_of(state: SearchState, categorize_cost: float = 0.1,
            refused: frozenset[MoveKey] = frozenset()) -> pw.Grid:
    """The static model of ``state``, its refusals in object-origin terms."""
    out: set[pw.Refusal] = set()
    for kind, label, src, dst in state.refused | refused:
        obj = state.objects.get(label)
        if obj is not None and kind in KIND_CODES:
            out.add((KIND_CODES[kind], obj.origin, src, dst))
    return pw.Grid(state.rows, state.cols, state.target_category, categorize_cost,
                   frozenset(out), state.placeable)


def particles(belief: ContextualBelief, n: int, rng: np.random.Generator, burn_in: int = 30
              ) -> list[pw.Sim]:
    """``n`` Gibbs samples of the world given the belief's evidence, as simulator worlds."""
    state = belief.state
    mrf = belief.solver.mrf
    allowed = state.evidence().allowed(mrf.n_vars, mrf.n_states)
    xs = gibbs_states(mrf, allowed, rng, n, burn_in=burn_in)
    unseen = np.flatnonzero(state.unseen())
    c = state.target_category
    at0 = [-1] * state.n_cells
    for o in state.objects.values():
        if o.cell is not None:
            at0[o.cell] = o.origin
    held = state.objects[state.held].origin if state.held is not None else -1
    known = sum(1 << int(i) for i in np.flatnonzero(~state.unseen()))
    cats = sum(1 << o.origin for o in state.objects.values() if o.category is not None)
    if len(unseen) and not (xs[:, unseen] == c).any():
        xs[:, unseen[int(rng.integers(len(unseen)))]] = c  # no particle can hide the target
    out = []
    for x in xs:
        hosts = unseen[x[unseen] == c]
        if not len(hosts):
            continue
        target = int(hosts[int(rng.integers(len(hosts)))])
        at = list(at0)
        for i in unseen:
            at[i] = int(i) if x[i] else -1
        out.append(pw.Sim(tuple(at), held, known, cats, tuple(int(v) for v in x), target))
    return out


def to_action(state: SearchState, grid: pw.Grid, sim: pw.Sim, act: pw.Act, value: float
              ) -> Action:
    kind = act[0]
    if kind == pw.CATEGORIZE:
        return Action("categorize", (act[1],), value)
    if kind == pw.CATEGORIZE_ALL:
        return Action("categorize", tuple(pw.uncategorized_visible(grid, sim)), value)
    if kind == pw.RELOCATE:
        return Action("relocate", (act[1], act[2]), value)
    if kind == pw.REMOVE:
        return Action("remove", (act[1],), value)
    return Action("replace", (act[1],), value)


def decide_pomcp(belief: ContextualBelief, rng: np.random.Generator,
                 settings: PomcpSettings | None = None,
                 refused: frozenset[MoveKey] = frozenset()) -> Decision:
    """One POMCP decision: the root action of largest value (``Decision.gain``: its value,
    minus the expected moves still to make)."""
    o = settings or PomcpSettings()
    t0 = time.perf_counter()
    state = belief.state
    seed = int(rng.integers(2**63))
    grid = grid_of(state, o.categorize_cost, refused)
    sims = particles(belief, o.particles, np.random.default_rng(seed), o.burn_in)
    if state.target_visible or not sims:
        return Decision((), 0.0, 1, "none", True, seconds=time.perf_counter() - t0)
    roots = [PState(s) for s in sims]
    policy = _Policy(grid, random.Random(seed + 1))
    root_actions = [a for a in policy.get_all_actions(roots[0]) if a.act[0] != pw.STOP]
    if not root_actions:
        return Decision((), 0.0, 1, "none", True, seconds=time.perf_counter() - t0)
    agent = pomdp_py.Agent(pomdp_py.Particles(roots), policy, _Transition(grid),
                           _Observation(), _Reward())
    planner = pomdp_py.POMCP(max_depth=o.max_depth, num_sims=max(o.simulations, 1),
                             planning_time=-1.0, discount_factor=o.discount,
                             exploration_const=o.exploration, num_visits_init=0, value_init=0,
                             rollout_policy=policy)
    saved = random.getstate()
    random.seed(seed)
    try:
        planner.plan(agent)
    finally:
        random.setstate(saved)
    tree = agent.tree
    scored: list[tuple[float, int, pw.Act]] = []
    for k, a in enumerate(root_actions):
        q = tree[a]
        if q is not None and q.num_visits > 0:
            scored.append((float(q.value), -k, a.act))
    if not scored:
        return Decision((), 0.0, 1, "none", True, seconds=time.perf_counter() - t0)
    scored.sort(reverse=True)
    acts = tuple(to_action(state, grid, sims[0], a, v) for v, _, a in scored[:4])
    return Decision((acts[0],), acts[0].gain, 1, "gain", False, acts,
                    time.perf_counter() - t0)


def settings_from(values: dict[str, Any] | None) -> PomcpSettings:
    """:class:`PomcpSettings` from a mapping of its field names (unknown names rejected)."""
    values = dict(values or {})
    names = set(PomcpSettings.__dataclass_fields__)
    unknown = sorted(set(values) - names)
    if unknown:
        raise ValueError(f"unknown POMCP settings {unknown}; known: {sorted(names)}")
    return PomcpSettings(**values)

