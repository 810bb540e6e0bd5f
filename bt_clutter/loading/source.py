"""Reading a tree file: its YAML with positions, its top-level sections, plain values.

A tree file is a mapping of :data:`TOP_LEVEL_KEYS`; a scene, grid, shelf scene or
context file given where a tree is expected is named as such (:func:`file_kind`).
"""

from __future__ import annotations

from pathlib import Path

from bt_clutter.loading.state import LoadState
from bt_clutter.params import describe
from bt_clutter.yamlsrc import (
    SourceFileError,
    YList,
    YMap,
    YNode,
    YScalar,
    did_you_mean,
    load_yaml_file,
)

TOP_LEVEL_KEYS = ("tree", "doc", "world", "primitives", "params", "blackboard", "inputs", "root")
# Keys that give away a file of another kind: a tabletop scene (docs/scene-format.md),
# a grid (docs/grid-format.md), a shelf scene (docs/shelf-format.md), a context
# (docs/context-format.md). ``generate:`` is a tabletop or a shelf scene's, by its keys.
OTHER_FILE_KINDS = {"scene": ("bricks", "sort_by"), "grid": ("rows", "cols", "layout"),
                    "shelf": ("objects",),
                    "context": ("context", "categories", "groups", "levels", "bands", "table",
                                "prior")}
KIND_NAMES = {"tree": "tree file", "scene": "tabletop scene file", "grid": "grid file",
              "shelf": "shelf scene file", "context": "context file"}
# How a tree's run is given a file of each kind.
KIND_USE = {"scene": "`bt-clutter run TREE --scene {name}`",
            "grid": "`bt-clutter run TREE --scene {name}`",
            "shelf": "`bt-clutter run TREE --scene {name}` (a tree of world shelf)",
            "context": "`bt-clutter run TREE --world-param context={name}`"}
SHELF_GENERATE = ("objects", "target_depth", "hidden", "large", "columns", "rows")
TREE_ONLY = ("root", "world", "primitives", "blackboard", "inputs", "params")
FOLDERS = {"scenes": "scene", "grids": "grid", "shelves": "shelf", "contexts": "context"}


def file_kind(doc: YNode, path: str | Path | None = None) -> str | None:
    """``"tree"``, ``"scene"``, ``"grid"``, ``"shelf"`` or ``"context"`` by a file's
    top-level keys, else by the folder it is in (``shelves/``...); None: unclear."""
    if not isinstance(doc, YMap):
        return None
    if any(key in doc for key in TREE_ONLY):
        return "tree"
    for kind, markers in OTHER_FILE_KINDS.items():
        if any(key in doc for key in markers):
            return kind
    generate = doc.get("generate")
    if isinstance(generate, YMap):
        return "shelf" if any(key in generate for key in SHELF_GENERATE) else "scene"
    if path is not None:
        folder = FOLDERS.get(Path(path).parent.name)
        if folder is not None:
            return folder
    return "scene" if generate is not None else None


def read_file(state: LoadState, path: Path) -> YMap | None:
    """The tree file at ``path`` (None, with the problems, when it is not one)."""
    try:
        doc = load_yaml_file(path)
    except SourceFileError as exc:
        state.problems.extend(exc.problems)
        return None
    if not isinstance(doc, YMap):
        state.problems.append(doc.problem(f"expected a tree file (a mapping with {', '.join(TOP_LEVEL_KEYS)}), got {doc.kind}"))
        return None
    kind = file_kind(doc, path)
    if kind in OTHER_FILE_KINDS:
        state.problems.append(doc.problem(
            f"this is a {KIND_NAMES[kind]}, not a tree file: give it to a tree's world with "
            f"{KIND_USE[kind].format(name=path.name)} (`bt-clutter validate` checks it "
            f"by the {KIND_NAMES[kind]} rules)"))
        return None
    for key, _node in doc.items():
        if key not in TOP_LEVEL_KEYS:
            state.problems.append(doc.key_node(key).problem(
                f"unknown top-level key {key!r}{did_you_mean(key, TOP_LEVEL_KEYS)}; "
                f"expected one of {', '.join(TOP_LEVEL_KEYS)}"))
    if "root" not in doc:
        state.problems.append(doc.problem("missing 'root': the tree's root node"))
    return doc


def mapping(state: LoadState, doc: YMap, key: str) -> YMap | None:
    """The section ``key`` of a file (None when absent or empty)."""
    node = doc.get(key)
    if node is None or (isinstance(node, YScalar) and node.value is None):
        return None
    if not isinstance(node, YMap):
        state.problems.append(node.problem(f"'{key}' must be a mapping, got {node.kind}"))
        return None
    return node


def scalar_str(state: LoadState, node: YNode, what: str) -> str | None:
    """A non-empty string value (None, with a problem naming ``what``, otherwise)."""
    if isinstance(node, YScalar) and isinstance(node.value, str) and node.value:
        return node.value
    state.problems.append(node.problem(f"{what} must be a string, got {describe(node.plain())}"))
    return None


def inputs(state: LoadState, doc: YMap) -> list[str]:
    """The keys a file's ``inputs:`` lists."""
    node = doc.get("inputs")
    if node is None:
        return []
    if not isinstance(node, YList):
        state.problems.append(node.problem("'inputs' must be a list of blackboard keys"))
        return []
    keys = [scalar_str(state, item, "an input key") for item in node]
    return [k for k in keys if k]
