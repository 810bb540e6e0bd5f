"""The registry of everything a tree file can name.

Four kinds of entries, each registered by a decorator where it is defined:

* node types (``@register_node``): py_trees behaviours built from a tree file;
* primitives (``@register_primitive``): implementations bound to a slot;
* worlds (``@register_world``): factories of simulated worlds;
* perception pipelines (``@register_perception``): observation -> belief.

Modules that register things are loaded from the ``bt_clutter.plugins``
entry-point group (this project's own ones included), so third-party packages
add node types and primitives with no change here::

    [project.entry-points."bt_clutter.plugins"]
    my_nodes = "my_pkg.bt_nodes"

Every entry lists itself (``bt-clutter nodes``): name, parameters with types
and defaults, blackboard keys read and written, and the first line of its doc.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any

from bt_clutter.params import Param

PLUGIN_GROUP = "bt_clutter.plugins"

# Modules of this project that register entries; loaded even when the package
# is used from a source checkout without installed entry points.
BUILTIN_PLUGINS = (
    "bt_clutter.nodes",
    "bt_clutter.testing",
    "bt_clutter.tasks",
    "bt_clutter.primitives",
    "bt_clutter.perception",
    "bt_clutter.sim",
)


@dataclass(frozen=True)
class Entry:
    """One registered thing and what it declares about itself."""

    kind: str
    name: str
    target: Any
    params: Mapping[str, Param] = field(default_factory=dict)
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    doc: str = ""
    # True when the node accepts parameters beyond ``params`` (validated elsewhere).
    open_params: bool = False
    # "leaf", "decorator" (takes ``child``) or "composite" (takes ``children``).
    arity: str = "leaf"

    @property
    def summary(self) -> str:
        return self.doc.strip().splitlines()[0] if self.doc.strip() else ""


_ENTRIES: dict[str, dict[str, Entry]] = {
    "node": {},
    "primitive": {},
    "world": {},
    "perception": {},
}
_loaded = False
_plugin_errors: list[str] = []


def _register(kind: str, name: str, target: Any, **info: Any) -> None:
    doc = info.pop("doc", None) or inspect.getdoc(target) or ""
    _ENTRIES[kind][name] = Entry(kind=kind, name=name, target=target, doc=doc, **info)


def register_node(
    name: str,
    *,
    params: Mapping[str, Param] | None = None,
    reads: tuple[str, ...] | list[str] = (),
    writes: tuple[str, ...] | list[str] = (),
    doc: str | None = None,
    open_params: bool = False,
    arity: str = "leaf",
) -> Callable[[Any], Any]:
    """Register a node type, called ``target(name=..., ctx=..., **params)``.

    Decorators (``arity="decorator"``) also get ``child=``, composites
    (``arity="composite"``) get ``children=``.

    ``reads``/``writes`` name blackboard keys; an entry ``"$param"`` means
    "the key named by parameter ``param``" so wiring is checked at load time;
    a trailing ``?`` marks a read the node can do without (not checked).
    """

    def deco(target: Any) -> Any:
        if isinstance(target, type):
            target.bt_reads = tuple(reads)
            target.bt_writes = tuple(writes)
        _register(
            "node",
            name,
            target,
            params=dict(params or getattr(target, "params", {}) or {}),
            reads=tuple(reads),
            writes=tuple(writes),
            doc=doc,
            open_params=open_params,
            arity=arity,
        )
        return target

    return deco


def register_primitive(name: str, *, doc: str | None = None) -> Callable[[type], type]:
    """Register a primitive class (see :mod:`bt_clutter.primitive`) under ``name``."""

    def deco(cls: type) -> type:
        _register("primitive", name, cls, params=dict(getattr(cls, "params", {}) or {}), doc=doc)
        return cls

    return deco


def register_world(
    name: str, *, params: Mapping[str, Param] | None = None, doc: str | None = None
) -> Callable[[Any], Any]:
    """Register a world factory ``factory(scene, seed, gui=False, **params) -> World``."""

    def deco(factory: Any) -> Any:
        _register("world", name, factory, params=dict(params or {}), doc=doc)
        return factory

    return deco


def register_perception(
    name: str, *, params: Mapping[str, Param] | None = None, doc: str | None = None
) -> Callable[[Any], Any]:
    """Register a perception pipeline ``pipeline(observation, previous, **params) -> belief``."""

    def deco(fn: Any) -> Any:
        _register("perception", name, fn, params=dict(params or {}), doc=doc)
        return fn

    return deco


def quiet_pybullet_import() -> None:
    """pybullet prints its build time from C on import; keep the CLI's output clean."""
    import os
    import sys

    if "pybullet" in sys.modules:
        return
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        try:
            importlib.import_module("pybullet")
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in (*saved, devnull):
                os.close(fd)
    except (ImportError, OSError):
        pass  # no pybullet or no real file descriptors: plugins report it themselves


def load_plugins() -> list[str]:
    """Import every plugin module once; return messages for those that failed."""
    global _loaded
    if _loaded:
        return list(_plugin_errors)
    _loaded = True
    quiet_pybullet_import()
    modules = list(BUILTIN_PLUGINS)
    for ep in entry_points(group=PLUGIN_GROUP):
        if ep.value not in modules:
            modules.append(ep.value)
    for module in modules:
        try:
            importlib.import_module(module)
        except Exception as exc:  # a broken plugin must not take the tool down
            _plugin_errors.append(f"plugin {module!r} failed to load: {exc}")
    return list(_plugin_errors)


def entries(kind: str) -> dict[str, Entry]:
    load_plugins()
    return _ENTRIES[kind]


def get(kind: str, name: str) -> Entry | None:
    return entries(kind).get(name)


def import_target(spec: str) -> Any:
    """Import ``package.module:Attr``; raises ImportError/AttributeError with a message."""
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise ImportError(f"expected 'package.module:Name', got {spec!r}")
    module = importlib.import_module(module_name)
    obj: Any = module
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj
