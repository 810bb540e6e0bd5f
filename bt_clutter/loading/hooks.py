"""What a node kind's load hook sees: :class:`NodeLoad`, one node being loaded.

A node type registered with ``on_load=`` gets a :class:`NodeLoad` once its own
declared parameters are checked (before it is built), and adds the checks and
bindings only it knows about; the loader knows no particular node. The
``primitive`` node checks its options against the primitive bound to its slot
(:mod:`bt_clutter.nodes.primitive_action`), ``observe`` its pipeline and that the
pipeline reads the tree's world (:mod:`bt_clutter.nodes.observe`)::

    def on_load(load: NodeLoad) -> None:
        pipeline = load.params.get("pipeline")
        entry = load.lookup("perception", pipeline, load.value("pipeline"))
        if entry is not None:
            load.check_extra_params(entry.params, f"perception pipeline {pipeline!r}")

Problems go through :meth:`NodeLoad.problem` at a position of the node's source
(:meth:`value`, :meth:`key`, :attr:`whole`); a problem makes the loader refuse the
node, and every problem of the file is still reported at once.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from bt_clutter.loading.parameters import check_extra_params
from bt_clutter.loading.state import LoadState, WorldBinding
from bt_clutter.params import Param
from bt_clutter.registry import Entry
from bt_clutter.yamlsrc import YMap, YNode


@dataclass
class NodeLoad:
    """One node being loaded, as its kind's ``on_load`` hook sees it."""

    entry: Entry
    params: dict[str, Any]  # checked, with defaults; a hook may fill the defaults of extras
    at: YNode  # the node's parameter mapping (its type key when it has none)
    whole: YNode  # the node's type key: problems about the whole node
    _state: LoadState

    @property
    def what(self) -> str:
        """``node 'observe'``: how messages name the node."""
        return f"node {self.entry.name!r}"

    @property
    def world(self) -> WorldBinding | None:
        """The world type the tree binds (None: the tree names none)."""
        return self._state.world

    def value(self, key: str) -> YNode:
        """Where parameter ``key``'s value is written (the node itself otherwise)."""
        node = self.at.get(key) if isinstance(self.at, YMap) else None
        return node or self.at

    def key(self, key: str) -> YNode:
        """Where parameter ``key``'s name is written (the node itself otherwise)."""
        return self.at.key_node(key) if isinstance(self.at, YMap) else self.at

    def problem(self, where: YNode, message: str) -> None:
        """Report a problem with the node at ``where``."""
        self._state.problems.append(where.problem(message))

    def lookup(self, kind: str, name: str, where: YNode) -> Entry | None:
        """A registry entry (a pipeline, a world), or None with the problem reported at
        ``where`` (unknown: with a "did you mean"; unavailable: why)."""
        return self._state.lookup(kind, name, where)

    def primitive(self, slot: str) -> type | None:
        """The class bound to ``slot`` so far (None: unbound, reported once the tree is
        built when nothing binds it: :meth:`use_slot`)."""
        return self._state.primitive_classes.get(slot)

    def use_slot(self, slot: str, where: YNode) -> None:
        """Record that the node runs the primitive bound to ``slot``."""
        self._state.used_slots.append((slot, where))
        if self._state.includes:
            self._state.slot_sites[id(where)] = self._state.includes[0]

    def check_extra_params(self, specs: Mapping[str, Param], owner: str) -> None:
        """Check the node's parameters beyond its declared ones against ``specs`` (those
        of what it runs, named ``owner``); fill their defaults in :attr:`params`."""
        check_extra_params(self._state, self.params, set(self.entry.params), specs, owner,
                           self.at, self.whole)
