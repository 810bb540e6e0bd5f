"""Primitive slots: a file's ``primitives:`` section (slot -> implementation), the
command line's ``--primitive`` and ``--world`` rebindings, and the slots nodes use.

    primitives: {spread: panda.spread, tumble: my_pkg.prims:Tumble}

An implementation is a registered primitive's name or ``package.module:Class``; it
must have ``plan()`` and ``execute()``, and the tree's world must provide the
capabilities it ``requires``. The root file binds first (the command line wins);
an included subtree binds only the slots still free. A slot a node uses but
nothing binds is reported once the whole tree is built (:func:`check_slots`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bt_clutter.contracts import is_primitive_class
from bt_clutter.loading.source import mapping, scalar_str
from bt_clutter.loading.state import LoadState, cli_node
from bt_clutter.loading.world import check_requires
from bt_clutter.registry import import_target, primitive_requires
from bt_clutter.yamlsrc import YMap, YNode, did_you_mean


def world_binding(state: LoadState, slot: str, node: YNode) -> tuple[str | None, YNode]:
    """The binding of a tree's slot once ``--world`` rebound the tree: the new
    world's default (a problem at the slot's binding when it has none)."""
    assert state.world_slots is not None
    spec = state.world_slots.get(slot)
    if spec is None:
        known = ", ".join(f"{k}={v}" for k, v in state.world_slots.items()) or "none"
        state.problems.append(node.problem(
            f"slot {slot!r}: world {state.world_override!r} (--world) has no default "
            f"binding for it{did_you_mean(slot, state.world_slots)}; its defaults: {known}; "
            f"bind it with --primitive {slot}=IMPLEMENTATION"))
    return spec, node


def primitives_section(state: LoadState, doc: YMap, params: Mapping[str, Any],
                       override: bool) -> None:
    """Bind the slots of a file's ``primitives:`` (``override``: the root file, where
    the command line's ``--primitive`` wins; an include binds only free slots)."""
    section = mapping(state, doc, "primitives")
    items: list[tuple[str, str | None, YNode]] = []
    if section is not None:
        for slot, node in section.items():
            state.declared_slots.add(slot)
            if override and slot in state.primitive_overrides:
                continue  # the command line rebinds this slot
            if state.world_slots is not None and slot not in state.primitive_overrides:
                if slot not in state.attempted:
                    items.append((slot, *world_binding(state, slot, node)))
                continue
            items.append((slot, scalar_str(state, node, f"implementation of slot {slot!r}"),
                          node))
    if override:
        for slot, override_spec in state.primitive_overrides.items():
            node = cli_node(override_spec)
            if not slot or not override_spec:
                state.problems.append(node.problem(
                    f"--primitive {slot}={override_spec}: expected SLOT=IMPLEMENTATION "
                    "(e.g. spread=panda.spread)"))
                continue
            items.append((slot, override_spec, node))
    for slot, spec, node in items:
        if spec is None:
            state.attempted.add(slot)  # reported already
            continue
        if not override and slot in state.attempted:
            continue
        state.attempted.add(slot)
        cls = resolve_primitive(state, spec, node)
        if cls is not None:
            check_requires(state, primitive_requires(cls), node,
                           f"primitive {spec!r} (slot {slot!r})")
            state.bindings[slot] = spec
            state.binding_nodes[slot] = node
            state.primitive_classes[slot] = cls


def resolve_primitive(state: LoadState, spec: str, node: YNode) -> type | None:
    """The class ``spec`` names (a registered name or ``package.module:Class``)."""
    if ":" in spec:
        try:
            target = import_target(spec)
        except (ImportError, AttributeError) as exc:
            state.problems.append(node.problem(f"cannot import primitive {spec!r}: {exc}"))
            return None
        except SyntaxError as exc:
            where = f"{exc.filename}:{exc.lineno}:{exc.offset or 1}" if exc.filename else ""
            state.problems.append(node.problem(
                f"cannot import primitive {spec!r}: syntax error in its module"
                + (f" at {where}" if where else "") + f": {exc.msg}"))
            return None
        except Exception as exc:  # the module raised while being imported
            state.problems.append(node.problem(
                f"cannot import primitive {spec!r}: importing its module raised "
                f"{type(exc).__name__}: {exc}"))
            return None
    else:
        entry = state.lookup("primitive", spec, node,
                             "; use a registered name (see `bt-clutter nodes`) or "
                             "'package.module:Class'")
        if entry is None:
            return None
        target = entry.target
    if not is_primitive_class(target):
        state.problems.append(node.problem(
            f"{spec!r} is not a primitive: expected a class with plan() and execute()"))
        return None
    return target


def check_slots(state: LoadState) -> None:
    """Every slot a node uses is bound; every ``--primitive`` names a slot of the tree."""
    for slot, node in state.used_slots:
        if slot not in state.attempted:
            bound = ", ".join(state.bindings) or "none"
            site = state.slot_sites.get(id(node))
            if site is not None:  # the including tree's to bind
                state.attempted.add(slot)  # report each slot once
                state.problems.append(site.node.problem(
                    f"included tree {site.name!r}: its node at {node.file}:{node.line}:"
                    f"{node.col} runs primitive slot {slot!r}, which nothing binds"
                    f"{did_you_mean(slot, state.bindings)}; bind it in this tree's "
                    f"'primitives:' ({slot}: IMPLEMENTATION) or with --primitive "
                    f"{slot}=IMPLEMENTATION (bound slots: {bound})"))
                continue
            state.problems.append(node.problem(
                f"primitive slot {slot!r} is not bound{did_you_mean(slot, state.bindings)}; "
                f"bind it under 'primitives:' (bound slots: {bound})"))
    known = state.declared_slots | {slot for slot, _ in state.used_slots}
    for slot in state.primitive_overrides:
        if slot and slot not in known:
            state.problems.append(cli_node().problem(
                f"--primitive {slot}=...: the tree has no primitive slot {slot!r}"
                f"{did_you_mean(slot, known)}; its slots: {', '.join(sorted(known)) or 'none'}"))
