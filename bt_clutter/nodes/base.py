"""Base class of the project's node types: declared blackboard keys, params, context.

    @register_node("brick_count_at_least", params={"n": Param(int, 1)}, reads=("belief",))
    class BrickCountAtLeast(Node):
        def update(self):
            ok = len(self.read("belief").bricks) >= self.params["n"]
            return Status.SUCCESS if ok else Status.FAILURE

Keys are logical names; the run's :class:`~bt_clutter.context.Context`
maps them to absolute blackboard keys (subtree scopes, remaps). A declared key
``"$items"`` means "the key named by parameter ``items``".
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import py_trees
from py_trees.common import Access, Status

from bt_clutter.context import Context

_MISSING = object()


def resolve_keys(declared: tuple[str, ...], params: dict[str, Any],
                 children: Sequence[str] = ()) -> list[str]:
    """Turn declared keys into logical key names: ``"belief"`` as it is, ``"$items"``
    the key named by parameter ``items``, ``"$checks[].key"`` the ``key`` field of
    every entry of list parameter ``checks``, ``"$namespace/#checks"`` the keys
    ``namespace/1`` .. ``namespace/N`` for the N entries of ``checks`` (what py_trees
    writes under a namespace), and ``"/{child}_done"`` one key per child, ``{child}``
    being the child's name in lower case with spaces as ``_`` (py_trees' idioms)."""
    keys: list[str] = []
    for k in declared:
        k = k.rstrip("?")  # "key?" marks an optional read (not checked at load time)
        if k.startswith("$") and "/#" in k:
            name, _, counted = k[1:].partition("/#")
            base, entries = params.get(name), params.get(counted)
            if isinstance(base, str) and base and isinstance(entries, list):
                keys.extend(f"{base.rstrip('/')}/{i}" for i in range(1, len(entries) + 1))
        elif "{child}" in k:
            keys.extend(k.replace("{child}", c.lower().replace(" ", "_")) for c in children)
        elif k.startswith("$") and "[]." in k:
            name, _, field = k[1:].partition("[].")
            entries = params.get(name)
            for entry in entries if isinstance(entries, list) else ():
                value = entry.get(field) if isinstance(entry, dict) else None
                if isinstance(value, str) and value:
                    keys.append(value)
        elif k.startswith("$"):
            value = params.get(k[1:])
            if isinstance(value, str) and value:
                keys.append(value)
        else:
            keys.append(k)
    return keys


class Node(py_trees.behaviour.Behaviour):
    """A py_trees behaviour with a context, validated params and declared keys."""

    bt_reads: ClassVar[tuple[str, ...]] = ()
    bt_writes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str, ctx: Context, **params: Any) -> None:
        super().__init__(name)
        self.ctx = ctx
        self.params = params
        self.bb = self.attach_blackboard_client(name=f"{name}-bb")
        self._keys: dict[str, str] = {}
        for key in resolve_keys(self.bt_reads, params):
            self._register(key, Access.READ)
        for key in resolve_keys(self.bt_writes, params):
            self._register(key, Access.WRITE)

    def _register(self, key: str, access: Access) -> None:
        absolute = self.ctx.key(key)
        if key in self._keys and access == Access.READ:
            return
        self._keys[key] = absolute
        self.bb.register_key(key=absolute, access=access)

    def read(self, key: str, default: Any = _MISSING) -> Any:
        """Value of logical key ``key``; ``default`` (or KeyError) when unset."""
        absolute = self._keys.get(key) or self.ctx.key(key)
        try:
            return self.bb.get(absolute)
        except KeyError:
            if default is _MISSING:
                raise KeyError(f"blackboard key {absolute!r} is not set") from None
            return default

    def write(self, key: str, value: Any) -> None:
        absolute = self._keys.get(key) or self.ctx.key(key)
        self.bb.set(absolute, value, overwrite=True)

    def fail(self, reason: str) -> Status:
        """Return FAILURE with ``reason`` as the feedback message (shown in events)."""
        self.feedback_message = reason
        return Status.FAILURE

    def update(self) -> Status:  # pragma: no cover - subclasses implement
        raise NotImplementedError
