"""The registry of everything a tree file can name, loaded lazily from plugins.

Four kinds of entries, each declared by a decorator where it is defined:

* node types (``@register_node``): py_trees behaviours built from a tree file;
* primitives (``@register_primitive``): implementations bound to a slot;
* worlds (``@register_world``): factories of simulated worlds;
* perception pipelines (``@register_perception``): observation -> belief.

Decorators only *declare* (per defining module); a :class:`Registry` object
adopts the declarations of the modules its plugins name. Plugins come from
the ``bt_clutter.plugins`` entry-point group, this project's own included::

    [project.entry-points."bt_clutter.plugins"]
    my_nodes = "my_pkg.bt_nodes"            # imported when the registry starts
    my_sim = "my_pkg.sim:PLUGIN"            # a manifest: imported on first use

A manifest maps modules to the names they register,
``{"my_pkg.sim.world": {"world": ["my_world"]}}``, so a module (and whatever
it imports: pybullet, open3d) is imported only when a tree names one of its
entries. A name registered twice is an error naming both sources; a plugin
that fails to import is reported wherever a tree names one of its entries.

Every entry lists itself (``bt-clutter nodes``): name, parameters with types
and defaults, blackboard keys read and written, the first line of its doc,
and the plugin that registered it.

Parameters are declared once, as a parameter dataclass
(:func:`bt_clutter.params.param` fields): ``@register_primitive("x.nudge",
params=NudgeParams)``; :func:`~bt_clutter.params.params_of` makes the entry's
``Param`` list from it. The older form, a dict of ``Param`` (``params={"distance":
Param(float, 0.05)}`` or a class attribute ``params``), still works for plugins.

A renamed entry keeps its old name for one release as a deprecated alias
(``aliases=("old.name",)``): the old name resolves to the same target, and its
listing says what to use instead.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import os
import sys
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from importlib.metadata import entry_points
from typing import Any

from bt_clutter.params import Param, is_params_class, params_of

PLUGIN_GROUP = "bt_clutter.plugins"
KINDS = ("node", "primitive", "world", "perception")
KIND_NAMES = {"node": "node type", "primitive": "primitive", "world": "world type",
              "perception": "perception pipeline"}

# A manifest: module -> kind -> names that importing the module registers.
Manifest = Mapping[str, Mapping[str, list[str] | tuple[str, ...]]]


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
    # Worlds: the slot bindings and parameters a tree gets when the command line's
    # ``--world NAME`` replaces the tree's own world (docs/tree-format.md, "Another world").
    slots: Mapping[str, str] = field(default_factory=dict)
    rebind_params: Mapping[str, Any] = field(default_factory=dict)
    # Nodes and primitives: the world capabilities (protocols of bt_clutter.contracts) they
    # need; the loader refuses them in a tree whose world does not provide each one.
    requires: tuple[type, ...] = ()
    # Worlds: the capabilities the worlds they build provide (checked when one is built).
    provides: tuple[type, ...] = ()
    # Perception pipelines: the world types whose observations they read (empty: any).
    worlds: tuple[str, ...] = ()
    # Nodes: ``on_load(load)``, the node kind's own load-time checks and bindings, called
    # with a bt_clutter.loading.hooks.NodeLoad once its declared params are checked.
    on_load: Callable[[Any], None] | None = None
    source: str = ""  # "module.qualname" of the declaration
    plugin: str = ""  # the plugin that brought it into a registry
    # A deprecated alias: the name to use instead (the entry is otherwise that one's).
    alias_of: str = ""

    @property
    def summary(self) -> str:
        if self.alias_of:
            return f"deprecated alias of {self.alias_of} (removed in the next release)"
        return self.doc.strip().splitlines()[0] if self.doc.strip() else ""

    @property
    def module(self) -> str:
        return self.source.rpartition(":")[0]


class DuplicateEntryError(Exception):
    """Two sources register the same name of one kind."""


# Declarations made by the decorators, per defining module, in declaration order.
_DECLARED: dict[str, list[Entry]] = {}


# What a decorator's ``params=`` takes: a parameter dataclass, or (older) a dict of Param.
ParamsSpec = Mapping[str, Param] | type | None


def _declare(kind: str, name: str, target: Any, aliases: tuple[str, ...] = (),
             **info: Any) -> None:
    doc = info.pop("doc", None) or inspect.getdoc(target) or ""
    module = getattr(target, "__module__", None) or "?"
    source = f"{module}:{getattr(target, '__qualname__', name)}"
    entry = Entry(kind=kind, name=name, target=target, doc=doc, source=source, **info)
    declared = _DECLARED.setdefault(module, [])
    declared.append(entry)
    declared.extend(replace(entry, name=alias, alias_of=name) for alias in aliases)


def _param_list(spec: ParamsSpec, target: Any) -> dict[str, Param]:
    """The entry's Param list from a decorator's ``params=`` (a dataclass, generated, or a
    dict); a dataclass is also kept on a class target as ``params_type`` (and its list as
    ``params``) so the framework can build the instance it passes."""
    if spec is None:
        spec = getattr(target, "params_type", None) or getattr(target, "params", None)
    if is_params_class(spec):
        assert isinstance(spec, type)
        declared = params_of(spec)
        if isinstance(target, type):
            setattr(target, "params_type", spec)  # noqa: B010
            setattr(target, "params", declared)  # noqa: B010
        return declared
    return dict(spec) if isinstance(spec, Mapping) else {}


def register_node(
    name: str,
    *,
    params: ParamsSpec = None,
    reads: tuple[str, ...] | list[str] = (),
    writes: tuple[str, ...] | list[str] = (),
    doc: str | None = None,
    open_params: bool = False,
    arity: str = "leaf",
    requires: tuple[type, ...] | list[type] = (),
    on_load: Callable[[Any], None] | None = None,
) -> Callable[[Any], Any]:
    """Declare a node type, called ``target(name=..., ctx=..., **params)``.

    Decorators (``arity="decorator"``) also get ``child=``, composites
    (``arity="composite"``) get ``children=``.

    ``reads``/``writes`` name blackboard keys; an entry ``"$param"`` means
    "the key named by parameter ``param``" so wiring is checked at load time;
    a trailing ``?`` marks a read the node can do without (not checked).

    ``params`` is a parameter dataclass (a class target gets it as ``params_type``; the
    node still receives the tree's values as keywords) or, the older form, a dict of
    :class:`~bt_clutter.params.Param`.

    ``requires`` names the world capabilities the node needs (protocols of
    :mod:`bt_clutter.contracts`, e.g. ``HasArm``): a tree whose world does not
    provide one is refused at the node's position, and the node reaches the world
    through ``ctx.world_as(HasArm)``. ``on_load(load)`` is the node kind's own
    load-time check (a :class:`bt_clutter.loading.hooks.NodeLoad`): ``primitive``
    checks its options against the primitive bound to its slot there, ``observe``
    its pipeline.
    """

    def deco(target: Any) -> Any:
        if isinstance(target, type):  # Node subclasses read their declared keys back
            setattr(target, "bt_reads", tuple(reads))  # noqa: B010
            setattr(target, "bt_writes", tuple(writes))  # noqa: B010
        _declare("node", name, target, params=_param_list(params, target),
                 reads=tuple(reads), writes=tuple(writes), doc=doc,
                 open_params=open_params, arity=arity, requires=tuple(requires),
                 on_load=on_load)
        return target

    return deco


def primitive_requires(cls: Any) -> tuple[type, ...]:
    """The world capabilities a primitive class needs: its ``requires`` class attribute
    (``ArmPrimitive`` subclasses: ``HasArm``), also for one named ``package.module:Class``."""
    return tuple(getattr(cls, "requires", ()) or ())


def register_primitive(name: str, *, params: ParamsSpec = None, doc: str | None = None,
                       aliases: tuple[str, ...] = (),
                       requires: tuple[type, ...] | None = None) -> Callable[[type], type]:
    """Declare a primitive class (see :mod:`bt_clutter.contracts`) under ``name``.

    ``params`` is its parameter dataclass (then ``plan`` gets an instance of it, defaults
    filled; the class gets ``params_type`` and the generated ``params``), or omitted: the
    class's own ``params_type``, else (older form) its ``params`` dict of Param.
    ``aliases`` are deprecated old names that still resolve to it for one release.
    ``requires``: the world capabilities it needs (default: the class's ``requires``
    attribute); binding it to a slot in a tree whose world lacks one is a load error."""

    def deco(cls: type) -> type:
        if requires is not None:
            setattr(cls, "requires", tuple(requires))  # noqa: B010  (module-path specs read it)
        _declare("primitive", name, cls, aliases, params=_param_list(params, cls), doc=doc,
                 requires=primitive_requires(cls))
        return cls

    return deco


def register_world(
    name: str, *, params: ParamsSpec = None, doc: str | None = None,
    slots: Mapping[str, str] | None = None, rebind_params: Mapping[str, Any] | None = None,
    provides: tuple[type, ...] | list[type] = (),
) -> Callable[[Any], Any]:
    """Declare a world factory ``factory(scene, seed, gui=False, **params) -> World``.

    ``slots`` (slot -> primitive) and ``rebind_params`` (parameter -> value) are what a
    tree written for another world gets when ``--world NAME`` rebinds it to this one:
    its slots are bound to these primitives (``--primitive`` still wins) and the
    world starts from these parameters instead of the tree's (``--world-param`` wins).

    ``provides`` lists the capabilities (protocols of :mod:`bt_clutter.contracts`:
    ``HasArm``, ``HasTray``, ``HasFrontReach``) every world the factory builds has:
    the loader checks nodes' and primitives' ``requires`` against it, the runner checks
    the built world against it."""

    def deco(factory: Any) -> Any:
        _declare("world", name, factory, params=_param_list(params or {}, None), doc=doc,
                 slots=dict(slots or {}), rebind_params=dict(rebind_params or {}),
                 provides=tuple(provides))
        return factory

    return deco


def register_perception(
    name: str, *, params: ParamsSpec = None, doc: str | None = None,
    worlds: tuple[str, ...] | list[str] = (),
) -> Callable[[Any], Any]:
    """Declare a perception pipeline ``pipeline(observation, previous, **params) -> belief``.

    ``worlds``: the world types whose observations it reads (empty: any world); an
    ``observe`` with it in a tree of another world is a load error."""

    def deco(fn: Any) -> Any:
        _declare("perception", name, fn, params=_param_list(params or {}, None), doc=doc,
                 worlds=tuple(worlds))
        return fn

    return deco


@contextlib.contextmanager
def quiet_c_output() -> Iterator[None]:
    """Silence the process's C-level stdout and stderr for a moment: pybullet prints
    its build time from C when imported. Python exceptions still propagate."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
    except (OSError, ValueError):  # no real file descriptors (captured output)
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    try:
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def import_quietly(module: str) -> Any:
    """``importlib.import_module`` with pybullet's import banner silenced."""
    if module in sys.modules:
        return sys.modules[module]
    with quiet_c_output():
        return importlib.import_module(module)


@dataclass
class _Lazy:
    plugin: str
    module: str


class Registry:
    """The entries one loader or run sees (see the module docstring)."""

    def __init__(self) -> None:
        self._entries: dict[str, dict[str, Entry]] = {k: {} for k in KINDS}
        self._lazy: dict[str, dict[str, _Lazy]] = {k: {} for k in KINDS}
        self._adopted: set[str] = set()
        self._problems: dict[tuple[str, str], str] = {}  # (kind, name) -> why unusable
        self.errors: list[str] = []  # plugin failures, in the order met

    # ------------------------------------------------------------ building
    @classmethod
    def from_entry_points(cls, group: str = PLUGIN_GROUP) -> Registry:
        """A registry of every plugin installed in ``group`` (this project's own included)."""
        reg = cls()
        for ep in sorted(entry_points(group=group), key=lambda e: e.name):
            reg.add_plugin(ep.name, ep.value)
        return reg

    def add_plugin(self, name: str, spec: str) -> None:
        """``spec`` is ``module`` (imported now) or ``module:MANIFEST`` (imported on use)."""
        module, _, attr = spec.partition(":")
        module, attr = module.strip(), attr.strip()
        try:
            if attr:
                manifest = getattr(import_quietly(module), attr)
                self._add_manifest(name, manifest)
            else:
                self._import(name, module)
        except DuplicateEntryError as exc:
            self.errors.append(str(exc))
        except Exception as exc:  # a broken plugin must not take the tool down
            self.errors.append(f"plugin {name!r} failed to load: {type(exc).__name__}: {exc}")

    def _add_manifest(self, plugin: str, manifest: Manifest) -> None:
        for module, kinds in manifest.items():
            for kind, names in kinds.items():
                if kind not in KINDS:
                    raise ValueError(f"manifest of {module!r} names unknown kind {kind!r}")
                for entry_name in names:
                    other = self._lazy[kind].get(entry_name) or self._entries[kind].get(entry_name)
                    if other is not None:
                        where = (f"plugin {other.plugin!r} (module {other.module})")
                        message = (f"{KIND_NAMES[kind]} {entry_name!r} is registered twice: by "
                                   f"{where} and by plugin {plugin!r} (module {module})")
                        self._problems[(kind, entry_name)] = message
                        self.errors.append(message)
                        continue
                    self._lazy[kind][entry_name] = _Lazy(plugin, module)

    def _import(self, plugin: str, module: str) -> None:
        before = set(_DECLARED)
        import_quietly(module)
        for mod in [m for m in _DECLARED
                    if m not in before or m == module or m.startswith(module + ".")]:
            self._adopt(plugin, mod)

    def _adopt(self, plugin: str, module: str) -> None:
        if module in self._adopted:
            return
        self._adopted.add(module)
        for entry in _DECLARED.get(module, []):
            self.add(replace(entry, plugin=entry.plugin or plugin))

    def add(self, entry: Entry) -> None:
        """Add one entry; a second source for the same name raises DuplicateEntryError."""
        table = self._entries[entry.kind]
        other = table.get(entry.name)
        if other is not None and other.source != entry.source:
            message = (f"{KIND_NAMES[entry.kind]} {entry.name!r} is registered twice: by "
                       f"{other.source} (plugin {other.plugin!r}) and by {entry.source} "
                       f"(plugin {entry.plugin!r})")
            self._problems[(entry.kind, entry.name)] = message
            raise DuplicateEntryError(message)
        table[entry.name] = entry
        self._lazy[entry.kind].pop(entry.name, None)

    def replace(self, entry: Entry) -> Entry | None:
        """Swap in ``entry`` for its name (test doubles, benchmarks); returns the old one."""
        old = self.get(entry.kind, entry.name)
        self._entries[entry.kind][entry.name] = entry
        return old

    # ------------------------------------------------------------ lookups
    def get(self, kind: str, name: str) -> Entry | None:
        """The entry, importing its plugin module on first use; None if unavailable."""
        if (kind, name) in self._problems:
            return None
        entry = self._entries[kind].get(name)
        if entry is not None:
            return entry
        lazy = self._lazy[kind].get(name)
        if lazy is None:
            return None
        try:
            self._import(lazy.plugin, lazy.module)
        except DuplicateEntryError:
            return None
        except Exception as exc:
            self._unusable(kind, name, f"plugin {lazy.plugin!r} failed to import "
                           f"{lazy.module}: {type(exc).__name__}: {exc}")
            return None
        entry = self._entries[kind].get(name)
        if entry is None:
            self._unusable(kind, name, f"plugin {lazy.plugin!r} lists {KIND_NAMES[kind]} "
                           f"{name!r} in module {lazy.module}, but importing it did not "
                           "register it")
        return entry

    def _unusable(self, kind: str, name: str, message: str) -> None:
        """Remember why a claimed ``name`` cannot be used (reported where a tree names it)."""
        self._lazy[kind].pop(name, None)
        self._problems[(kind, name)] = message
        self.errors.append(message)

    def is_claimed(self, kind: str, name: str) -> bool:
        """Whether some plugin registers (or claims, in its manifest) ``name``."""
        return (name in self._entries[kind] or name in self._lazy[kind]
                or (kind, name) in self._problems)

    def names(self, kind: str) -> list[str]:
        """Every name of ``kind`` (loaded or not), for listings and did-you-mean."""
        return sorted({*self._entries[kind], *self._lazy[kind]})

    def entries(self, kind: str) -> dict[str, Entry]:
        """Every entry of ``kind``, importing whatever that takes (``bt-clutter nodes``)."""
        for name in list(self._lazy[kind]):
            self.get(kind, name)
        return dict(self._entries[kind])

    def problem(self, kind: str, name: str) -> str | None:
        """Why ``name`` cannot be used although something claims it (import error, duplicate);
        for an unknown name, the plugins that failed to load (they might have had it)."""
        if (kind, name) in self._problems:
            return self._problems[(kind, name)]
        if name not in self._entries[kind] and name not in self._lazy[kind] and self.errors:
            return "; ".join(self.errors)
        return None


_default: Registry | None = None


def default_registry() -> Registry:
    """The process-wide registry of the installed plugins (built on first use)."""
    global _default
    if _default is None:
        _default = Registry.from_entry_points()
    return _default


def reset_default_registry() -> None:
    """Forget the process-wide registry (tests that install plugins)."""
    global _default
    _default = None


def import_target(spec: str) -> Any:
    """Import ``package.module:Attr``; raises ImportError/AttributeError with a message."""
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise ImportError(f"expected 'package.module:Name', got {spec!r}")
    module = import_quietly(module_name)
    obj: Any = module
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj
