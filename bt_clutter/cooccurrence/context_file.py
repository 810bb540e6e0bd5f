"""Context files: a co-occurrence prior in YAML (format: ``docs/context-format.md``).

::

    context: default
    prior: designed potentials (synthetic)
    categories:
      - {name: Mugs & Glasses, objects: [red mug, wine glass]}
      - Bowls
    groups:
      - [Mugs & Glasses, Bowls]
    levels: {high: 2.0, medium: 1.0, low: 0.5}
    bands: {near: 1.5, medium: 3.0}
    free: {free: 1.3, object: 1.3}

Every problem of a file is reported at once as ``FILE:LINE:COL: message``
with a "did you mean" for misspelt keys and category names
(:class:`bt_clutter.yamlsrc.SourceFileError`). :func:`load_context` also
takes the name of a shipped context (``default``, ``swapped``, ``thesis-levels``).

    >>> m = loads_context("categories: [A, B, C]\\ngroups: [[A, B]]\\n")
    >>> m.categories, m.groups
    (('A', 'B', 'C'), ((0, 1),))
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from bt_clutter.cooccurrence.model import (
    BANDS,
    DEFAULT_BANDS,
    DEFAULT_LEVELS,
    LEVELS,
    RELATIONS,
    THESIS_TABLE,
    ContextModel,
)
from bt_clutter.params import Param
from bt_clutter.yamlsrc import (
    Problem,
    SourceFileError,
    YList,
    YMap,
    YNode,
    YScalar,
    did_you_mean,
    load_yaml_file,
    loads,
)

KEYS = ("context", "prior", "doc", "categories", "groups", "levels", "bands", "table", "free")
CATEGORY_KEYS = ("name", "objects")
FREE_KEYS = ("free", "object")
BAND_KEYS = ("near", "medium")
SHIPPED = ("default", "swapped", "thesis-levels")


def _unknown_keys(node: YMap, allowed: tuple[str, ...], what: str, problems: list[Problem]) -> None:
    for key in node.entries:
        if key not in allowed:
            problems.append(node.key_node(key).problem(
                f"unknown {what} key {key!r}{did_you_mean(key, allowed)}; expected one of "
                f"{', '.join(allowed)}"))


def _string(node: YNode, what: str, problems: list[Problem]) -> str | None:
    if isinstance(node, YScalar) and isinstance(node.value, str) and node.value.strip():
        return node.value.strip()
    problems.append(node.problem(f"{what}: expected a non-empty string, got "
                                 f"{node.kind if not isinstance(node, YScalar) else repr(node.value)}"))
    return None


def _positive(node: YNode, what: str, problems: list[Problem]) -> float | None:
    v = node.value if isinstance(node, YScalar) else None
    if isinstance(v, bool) or not isinstance(v, int | float):
        problems.append(node.problem(f"{what}: expected a positive number, got "
                                     f"{node.kind if v is None else repr(v)}"))
        return None
    if not v > 0:
        problems.append(node.problem(f"{what}: expected a positive number, got {v}"))
        return None
    return float(v)


def _map(node: YNode | None, what: str, problems: list[Problem]) -> YMap | None:
    if node is None:
        return None
    if not isinstance(node, YMap):
        problems.append(node.problem(f"{what}: expected a mapping, got {node.kind}"))
        return None
    return node


def _categories(node: YNode, problems: list[Problem]) -> tuple[list[str], list[tuple[str, ...]]]:
    names: list[str] = []
    objects: list[tuple[str, ...]] = []
    if not isinstance(node, YList) or len(node) == 0:
        problems.append(node.problem("categories: expected a non-empty list of category names "
                                     "or {name, objects} mappings"))
        return names, objects
    for item in node:
        objs: tuple[str, ...] = ()
        if isinstance(item, YMap):
            _unknown_keys(item, CATEGORY_KEYS, "category", problems)
            name_node = item.get("name")
            if name_node is None:
                problems.append(item.problem("category: 'name' is required"))
                continue
            name = _string(name_node, "category name", problems)
            objs_node = item.get("objects")
            if objs_node is not None:
                if not isinstance(objs_node, YList):
                    problems.append(objs_node.problem(
                        f"objects: expected a list of object names, got {objs_node.kind}"))
                else:
                    objs = tuple(s for s in (_string(o, "object name", problems)
                                             for o in objs_node) if s)
        else:
            name = _string(item, "category", problems)
        if name is None:
            continue
        if name in names:
            problems.append(item.problem(f"category {name!r} is listed twice"))
            continue
        names.append(name)
        objects.append(objs)
    return names, objects


def parse_context(doc: YNode) -> ContextModel:
    """A :class:`ContextModel` from a positioned YAML document; raises SourceFileError."""
    if not isinstance(doc, YMap):
        raise SourceFileError([doc.problem(f"expected a context (a mapping), got {doc.kind}")])
    problems: list[Problem] = []
    _unknown_keys(doc, KEYS, "context", problems)
    name = "context"
    if "context" in doc:
        name = _string(doc["context"], "context", problems) or name
    prior = "designed potentials (synthetic)"
    if "prior" in doc:
        prior = _string(doc["prior"], "prior", problems) or prior
    cat_node = doc.get("categories")
    if cat_node is None:
        problems.append(doc.problem("a context needs 'categories'"))
        names: list[str] = []
        objects: list[tuple[str, ...]] = []
    else:
        names, objects = _categories(cat_node, problems)
    groups: list[tuple[int, ...]] = []
    gnode = doc.get("groups")
    if gnode is not None:
        if not isinstance(gnode, YList):
            problems.append(gnode.problem(f"groups: expected a list of lists of category names, "
                                          f"got {gnode.kind}"))
        else:
            grouped: dict[str, YNode] = {}
            for g in gnode:
                if not isinstance(g, YList) or len(g) == 0:
                    problems.append(g.problem("group: expected a non-empty list of category names"))
                    continue
                members: list[int] = []
                for member in g:
                    cat = _string(member, "group member", problems)
                    if cat is None:
                        continue
                    if cat not in names:
                        problems.append(member.problem(
                            f"unknown category {cat!r}{did_you_mean(cat, names)}; categories are "
                            f"{', '.join(names)}"))
                        continue
                    if cat in grouped:
                        problems.append(member.problem(
                            f"category {cat!r} is already in the group at line "
                            f"{grouped[cat].line}"))
                        continue
                    grouped[cat] = member
                    members.append(names.index(cat))
                if members:
                    groups.append(tuple(members))
    levels = dict(DEFAULT_LEVELS)
    lnode = _map(doc.get("levels"), "levels", problems)
    if lnode is not None:
        _unknown_keys(lnode, LEVELS, "levels", problems)
        for key, node in lnode.items():
            if key in LEVELS:
                v = _positive(node, f"levels.{key}", problems)
                if v is not None:
                    levels[key] = v
    bands = list(DEFAULT_BANDS)
    bnode = _map(doc.get("bands"), "bands", problems)
    if bnode is not None:
        _unknown_keys(bnode, BAND_KEYS, "bands", problems)
        for k, key in enumerate(BAND_KEYS):
            if key in bnode:
                v = _positive(bnode[key], f"bands.{key}", problems)
                if v is not None:
                    bands[k] = v
        if bands[0] > bands[1]:
            problems.append(bnode.problem(f"bands: near ({bands[0]}) must not exceed medium "
                                          f"({bands[1]})"))
    table = {b: dict(THESIS_TABLE[b]) for b in BANDS}
    tnode = _map(doc.get("table"), "table", problems)
    if tnode is not None:
        _unknown_keys(tnode, BANDS, "table", problems)
        for band, row in tnode.items():
            rnode = _map(row, f"table.{band}", problems)
            if band not in BANDS or rnode is None:
                continue
            _unknown_keys(rnode, RELATIONS, f"table.{band}", problems)
            for rel, lv in rnode.items():
                level = _string(lv, f"table.{band}.{rel}", problems)
                if rel not in RELATIONS or level is None:
                    continue
                if level not in LEVELS:
                    problems.append(lv.problem(f"table.{band}.{rel}: unknown level {level!r}"
                                               f"{did_you_mean(level, LEVELS)}; expected one of "
                                               f"{', '.join(LEVELS)}"))
                    continue
                table[band][rel] = level
    free = {"free": 1.3, "object": 1.3}
    fnode = _map(doc.get("free"), "free", problems)
    if fnode is not None:
        _unknown_keys(fnode, FREE_KEYS, "free", problems)
        for key in FREE_KEYS:
            if key in fnode:
                v = _positive(fnode[key], f"free.{key}", problems)
                if v is not None:
                    free[key] = v
    if problems:
        raise SourceFileError(problems)
    return ContextModel(tuple(names), tuple(groups), levels, (bands[0], bands[1]), table,
                        free["free"], free["object"],
                        tuple(objects) if any(objects) else (), name, prior)


def loads_context(text: str, file: str = "<string>") -> ContextModel:
    return parse_context(loads(text, file))


def shipped_context_path(name: str) -> Path:
    """The file of a shipped context (``trees/contexts/NAME.yaml``)."""
    return Path(str(resources.files("bt_clutter.trees") / "contexts" / f"{name}.yaml"))


@lru_cache(maxsize=32)
def _load_cached(path: str, mtime: float) -> ContextModel:
    return parse_context(load_yaml_file(path))


def load_context(source: str | Path) -> ContextModel:
    """A context from a file path or a shipped context's name."""
    text = str(source)
    if text in SHIPPED and not Path(text).exists():
        path = shipped_context_path(text)
    else:
        path = Path(text)
        if not path.exists() and not text.endswith((".yaml", ".yml")):
            raise SourceFileError([Problem(text, 1, 1, f"no context file {text!r} and no shipped "
                                           f"context of that name{did_you_mean(text, SHIPPED)}; "
                                           f"shipped: {', '.join(SHIPPED)}")])
    try:
        mtime = path.stat().st_mtime
    except OSError:
        mtime = 0.0
    return _load_cached(str(path), mtime)


@dataclass(frozen=True)
class ContextParam(Param):
    """A parameter naming a context: checked by loading it, so a bad context file is
    reported when the tree loads (with the file's own positions), not on first use."""

    def check(self, value: Any) -> str | None:
        error = super().check(value)
        if error is not None or value is None:
            return error
        try:
            load_context(str(value))
        except SourceFileError as exc:
            return "names a context with problems:\n  " + "\n  ".join(
                str(p) for p in exc.problems)
        return None


def default_context() -> ContextModel:
    """The shipped default context (thesis 4.5's five categories, two groups)."""
    return load_context("default")
