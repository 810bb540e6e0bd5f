"""Load a YAML tree file into a py_trees tree, validating everything first.

The file format is documented in ``docs/tree-format.md``. Loading is one pass
that builds the tree and collects every problem it meets (unknown node types
with a "did you mean", bad parameters, missing children, unbound primitive
slots, blackboard keys nobody writes, include cycles, world capabilities a
node needs and the world lacks), then raises one
:class:`~bt_clutter.yamlsrc.SourceFileError` listing them all with positions.
Nothing is ticked and no world is needed to load, so ``bt-clutter validate``
and ``bt-clutter run`` check exactly the same things. The stages live in
:mod:`bt_clutter.loading`.

    loaded = load_tree("trees/explore.yaml")
    loaded.root          # a py_trees behaviour
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees

from bt_clutter.context import Context, RunState
from bt_clutter.loading.bindings import check_slots, primitives_section
from bt_clutter.loading.blackboard import blackboard_section, check_blackboard
from bt_clutter.loading.build import build_root
from bt_clutter.loading.parameters import tree_params
from bt_clutter.loading.source import (
    OTHER_FILE_KINDS,
    TOP_LEVEL_KEYS,
    file_kind,
    read_file,
    scalar_str,
)
from bt_clutter.loading.state import COMMAND_LINE, LoadState, NodeInfo
from bt_clutter.loading.world import world_section
from bt_clutter.registry import Registry
from bt_clutter.shipped import tree_path
from bt_clutter.yamlsrc import Problem, SourceFileError

__all__ = ["COMMAND_LINE", "OTHER_FILE_KINDS", "TOP_LEVEL_KEYS", "LoadedTree", "NodeInfo",
           "file_kind", "load_tree", "unique_paths"]


@dataclass
class LoadedTree:
    path: Path
    name: str
    doc: str
    root: py_trees.behaviour.Behaviour
    ctx: Context
    world_type: str | None
    world_params: dict[str, Any]
    params: dict[str, Any]
    bindings: dict[str, str]  # slot -> implementation spec
    blackboard: dict[str, Any]  # absolute key -> initial value
    info: dict[int, NodeInfo]  # id(behaviour) -> info
    paths: dict[int, str] = field(default_factory=dict)  # id(behaviour) -> unique path

    def seed_blackboard(self) -> None:
        """Write the tree's initial ``blackboard:`` values (the runner does this first)."""
        for key, value in self.blackboard.items():
            py_trees.blackboard.Blackboard.set(key, value)

    @property
    def node_count(self) -> int:
        return sum(1 for _ in self.root.iterate())


def unique_paths(root: py_trees.behaviour.Behaviour) -> dict[int, str]:
    """A unique, readable path per node: names from the root joined by ``/``, with a
    ``[k]`` suffix where siblings share a name (``one round/sequence[2]/spread``)."""
    def clean(name: str) -> str:
        return " ".join(str(name).split())

    paths = {id(root): clean(root.name)}
    stack = [root]
    while stack:
        node = stack.pop()
        children = list(getattr(node, "children", []))
        names = [clean(c.name) for c in children]
        seen: dict[str, int] = {}
        for child, name in zip(children, names, strict=True):
            seen[name] = seen.get(name, 0) + 1
            label = f"{name}[{seen[name]}]" if names.count(name) > 1 else name
            paths[id(child)] = f"{paths[id(node)]}/{label}"
            stack.append(child)
    return paths


def _load_root_file(state: LoadState, path: Path) -> dict[str, Any]:
    """Every stage on the root file, in order; raises SourceFileError listing the problems."""
    doc = read_file(state, path)
    if doc is None:
        raise SourceFileError(state.problems)
    name = doc.get("tree")
    tree_name = path.stem
    if name is not None:
        tree_name = scalar_str(state, name, "'tree' (the tree's name)") or tree_name
    doc_node = doc.get("doc")
    doc_text = str(doc_node.plain()) if doc_node is not None and doc_node.plain() else ""

    params = tree_params(state, doc, path, state.param_overrides, top=True)
    ctx = state.ctx.child("/", params, {})
    world_type, world_params = world_section(state, doc, params)
    primitives_section(state, doc, params, override=True)
    blackboard_section(state, doc, ctx, params)
    root = build_root(state, doc, ctx, path, (path.resolve(),))
    check_slots(state)
    check_blackboard(state)
    if state.problems or root is None:
        raise SourceFileError(state.problems or [doc.problem("the tree could not be built")])
    return {"name": tree_name, "doc": doc_text, "root": root, "world_type": world_type,
            "world_params": world_params, "params": params, "ctx": ctx}


def load_tree(path: str | Path, *, params: Mapping[str, Any] | None = None,
              primitives: Mapping[str, str] | None = None,
              world_params: Mapping[str, Any] | None = None, world: str | None = None,
              run: RunState | None = None, registry: Registry | None = None) -> LoadedTree:
    """Load and validate ``path`` (a file, or a shipped tree's name such as ``sort``);
    raise SourceFileError listing every problem.

    ``params``, ``primitives`` and ``world_params`` override the file's (as
    ``--param``, ``--primitive`` and ``--world-param`` do); ``world`` replaces the
    file's world type (``--world``: the tree's slots get the new world's default
    bindings, see :func:`bt_clutter.registry.register_world`): unknown names and
    values of the wrong type are problems too. Node types, primitives, worlds
    and pipelines come from ``registry`` (default: the run's, else the installed
    plugins').
    """
    try:
        path = tree_path(path)
    except FileNotFoundError as exc:
        raise SourceFileError([Problem(str(path), 1, 1, str(exc))]) from None
    if run is None:
        run = RunState() if registry is None else RunState(registry=registry)
    elif registry is not None:
        run.registry = registry
    ctx = Context(run=run)
    state = LoadState.start(ctx, params or {}, primitives or {}, world_params or {}, world)
    if not path.is_file():
        raise SourceFileError([Problem(str(path), 1, 1, "no such tree file")])
    built = _load_root_file(state, path)
    ctx = built["ctx"]
    for slot, cls in state.primitive_classes.items():
        ctx.run.primitives[slot] = cls()
    paths = unique_paths(built["root"])
    for key, info in state.info.items():
        info.path = paths.get(key, "")
    return LoadedTree(
        path=path, name=built["name"], doc=built["doc"], root=built["root"], ctx=ctx,
        world_type=built["world_type"], world_params=built["world_params"],
        params=built["params"], bindings=dict(state.bindings), blackboard=state.blackboard,
        info=state.info, paths=paths,
    )
