"""The run's random streams: one ``SeedSequence(seed)``, one named stream per consumer.

Every random choice of a run draws from a stream named after what draws, never from
a generator shared by order of use, so adding a node (or a draw) to one consumer
does not shift what another draws::

    streams = Streams(seed=5)
    streams.spawn("perception")            # a fresh generator per observation
    streams.node("sort/one round/plan")    # one generator per planner node, by its path
    streams.scene_seed                     # 5: what the scene generators are given

The streams (:data:`STREAMS`):

* ``scene``: the scene generators (bricks, shelf objects, grids, Gibbs worlds). They
  take an integer seed and build their generators from it; that integer is the run's
  seed itself (the root sequence), so ``--seed N`` generates the scene it generated
  before the streams existed;
* ``perception``: the plane RANSAC of the tabletop and shelf pipelines, one child per
  observation (:meth:`Streams.spawn`: observation ``k`` draws from child ``k``);
* ``sensor``: the camera's depth noise (world parameter ``depth_noise``,
  :mod:`bt_clutter.sim.depth_noise`): one generator for the run, consumed frame by frame
  (every frame draws the same number of samples);
* ``node:<path>``: one per node that samples (shelf target poses, random planners,
  the exploration's random policy, ``probabilistic_behaviour``), keyed by the node's
  unique path in the tree (:func:`bt_clutter.loader.unique_paths`).

Each named stream is the child ``SeedSequence(seed, spawn_key=(key(name),))``, with
``key`` a 128-bit hash of the name: independent of the root and of each other.

Pins replay fixed randomness (:func:`parse_pins`, ``--pin NAME=VALUE``): a value is
an integer or ``seed`` (the run's seed). ``perception=N``: every observation draws
from a fresh ``default_rng(N)``; ``nodes=N``: every node draws from one shared
``default_rng(N)``; ``node:<path>=N``, ``sensor=N``: that stream is ``default_rng(N)``;
``scene=N``: the scene generators get ``N``. The randomness of runs before the streams
existed is ``perception=0`` and ``nodes=seed`` (:data:`BEFORE_STREAMS`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

SCENE = "scene"
PERCEPTION = "perception"
SENSOR = "sensor"
NODE_PREFIX = "node:"
NODES = "nodes"  # pins every node stream at once
STREAMS = (SCENE, PERCEPTION, SENSOR)
RUN_SEED = "seed"  # a pin's value meaning "the run's seed"
# How every run drew before the named streams: RANSAC from a fresh default_rng(0) per
# observation, every sampling node from one generator default_rng(seed) in tick order.
BEFORE_STREAMS: Mapping[str, int | str] = {PERCEPTION: 0, NODES: RUN_SEED}


class PinError(ValueError):
    """A pin that names no stream or gives no seed."""


def stream_key(name: str) -> int:
    """The spawn-key word of stream ``name``: a 128-bit hash with its top bit set (so it
    is always four 32-bit words and no two keys of different names can coincide)."""
    digest = hashlib.sha256(name.encode("utf-8")).digest()[:16]
    return int.from_bytes(digest, "little") | (1 << 127)


def check_pin_name(name: str) -> None:
    """Raise :class:`PinError` unless ``name`` is a stream a pin may name."""
    if name in (*STREAMS, NODES) or (name.startswith(NODE_PREFIX) and len(name) > len(NODE_PREFIX)):
        return
    raise PinError(f"no random stream {name!r} to pin; streams: {', '.join(STREAMS)}, "
                   f"{NODES} (every node), {NODE_PREFIX}<node path>")


def parse_pins(items: Iterable[str] | Mapping[str, Any] | None) -> dict[str, int | str]:
    """``["perception=0", "nodes=seed"]`` (or a mapping) -> ``{"perception": 0, "nodes":
    "seed"}``, checked: known stream names, values a non-negative integer or ``seed``."""
    if items is None:
        return {}
    pairs: list[tuple[str, Any]] = []
    if isinstance(items, Mapping):
        pairs = list(items.items())
    else:
        for item in items:
            name, eq, value = str(item).partition("=")
            if not eq:
                raise PinError(f"a pin is NAME=VALUE (e.g. perception=0), got {item!r}")
            pairs.append((name.strip(), value.strip()))
    out: dict[str, int | str] = {}
    for name, value in pairs:
        check_pin_name(name)
        out[name] = _pin_value(name, value)
    return out


def _pin_value(name: str, value: Any) -> int | str:
    if value == RUN_SEED:
        return RUN_SEED
    if isinstance(value, str):
        try:
            value = int(value)
        except ValueError:
            raise PinError(f"pin {name}: expected a non-negative integer or 'seed', "
                           f"got {value!r}") from None
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise PinError(f"pin {name}: expected a non-negative integer or 'seed', got {value!r}")
    return value


class Streams:
    """The named random streams of one run (see the module docstring)."""

    def __init__(self, seed: int, pins: Mapping[str, int | str] | None = None) -> None:
        if seed < 0:
            raise ValueError(f"the seed must be a non-negative integer, got {seed}")
        self.seed = int(seed)
        self.pins: dict[str, int | str] = parse_pins(pins)
        self.root = np.random.SeedSequence(self.seed)
        self._generators: dict[str, np.random.Generator] = {}
        self._spawned: dict[str, int] = {}

    def _pinned(self, name: str) -> int | None:
        value = self.pins.get(name)
        if value is None:
            return None
        return self.seed if value == RUN_SEED else int(value)

    @property
    def scene_seed(self) -> int:
        """The integer the scene generators are given: the run's seed (or its pin)."""
        pinned = self._pinned(SCENE)
        return self.seed if pinned is None else pinned

    def sequence(self, name: str, *index: int) -> np.random.SeedSequence:
        """The seed sequence of stream ``name`` (of its child ``index``, if given)."""
        return np.random.SeedSequence(self.root.entropy,
                                      spawn_key=(*self.root.spawn_key, stream_key(name), *index))

    def generator(self, name: str) -> np.random.Generator:
        """Stream ``name``'s generator: made at first use, then the same one (consumed)."""
        found = self._generators.get(name)
        if found is None:
            pinned = self._pinned(name)
            found = np.random.default_rng(self.sequence(name) if pinned is None else pinned)
            self._generators[name] = found
        return found

    def spawn(self, name: str) -> np.random.Generator:
        """A fresh generator of stream ``name`` per call: call ``k`` draws from child ``k``
        (pinned: every call from a fresh ``default_rng(pin)``, the same samples)."""
        pinned = self._pinned(name)
        if pinned is not None:
            return np.random.default_rng(pinned)
        k = self._spawned.get(name, 0)
        self._spawned[name] = k + 1
        return np.random.default_rng(self.sequence(name, k))

    def node(self, path: str) -> np.random.Generator:
        """The generator of the node at ``path`` (its unique path in the tree)."""
        name = NODE_PREFIX + path
        if name not in self.pins and NODES in self.pins:
            shared = self._generators.get(NODES)
            if shared is None:
                shared = self._generators[NODES] = np.random.default_rng(self._pinned(NODES))
            return shared
        return self.generator(name)

    def perception(self) -> np.random.Generator:
        """The generator of the next observation's perception (``spawn("perception")``)."""
        return self.spawn(PERCEPTION)


__all__ = ["BEFORE_STREAMS", "NODES", "PERCEPTION", "SCENE", "SENSOR", "STREAMS", "PinError",
           "Streams", "parse_pins", "stream_key"]
