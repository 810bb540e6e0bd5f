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
(:class:`bt_clutter.yamlsrc.SourceFileError`; fields checked by
:class:`bt_clutter.file_fields.Fields`). :func:`load_context` also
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
from bt_clutter.file_fields import EXPECTED, Fields, top_mapping
from bt_clutter.params import Param
from bt_clutter.yamlsrc import (
    Problem,
    SourceFileError,
    YList,
    YMap,
    YNode,
    did_you_mean,
    load_yaml_file,
    loads,
)

KEYS = ("context", "prior", "doc", "categories", "groups", "levels", "bands", "table", "free")
CATEGORY_KEYS = ("name", "objects")
FREE_KEYS = ("free", "object")
BAND_KEYS = ("near", "medium")
SHIPPED = ("default", "swapped", "thesis-levels")
# The most categories a context may name: every cell of the MRF has one state per
# category (plus free) and every pair of cells a table of them, so inference grows with
# the square; the thesis uses 5. A bound, checked before anything is built.
MAX_CATEGORIES = 30


def _categories(node: YNode, f: Fields) -> tuple[list[str], list[tuple[str, ...]]]:
    names: list[str] = []
    objects: list[tuple[str, ...]] = []
    if not isinstance(node, YList) or len(node) == 0:
        f.add(node, "categories: expected a non-empty list of category names "
                    "or {name, objects} mappings")
        return names, objects
    if len(node) > MAX_CATEGORIES:
        f.add(node, f"a context names at most {MAX_CATEGORIES} categories; this one names "
                    f"{len(node)}")
        return names, objects
    for item in node:
        objs: tuple[str, ...] = ()
        if isinstance(item, YMap):
            f.keys(item, CATEGORY_KEYS, "category")
            name_node = item.get("name")
            if name_node is None:
                f.add(item, "category: 'name' is required")
                continue
            name = f.text(name_node, "category name")
            objs_node = item.get("objects")
            if objs_node is not None:
                if not isinstance(objs_node, YList):
                    f.add(objs_node, f"objects: expected a list of object names, "
                                     f"got {objs_node.kind}")
                else:
                    objs = tuple(s for s in (f.text(o, "object name") for o in objs_node) if s)
        else:
            name = f.text(item, "category")
        if name is None or not f.once(item, name, names, f"category {name!r}"):
            continue
        names.append(name)
        objects.append(objs)
    return names, objects


def _groups(node: YNode, names: list[str], f: Fields) -> list[tuple[int, ...]]:
    groups: list[tuple[int, ...]] = []
    if not isinstance(node, YList):
        f.add(node, f"groups: expected a list of lists of category names, got {node.kind}")
        return groups
    grouped: dict[str, YNode] = {}
    for g in node:
        if not isinstance(g, YList) or len(g) == 0:
            f.add(g, "group: expected a non-empty list of category names")
            continue
        members: list[int] = []
        for member in g:
            cat = f.text(member, "group member")
            if cat is None:
                continue
            if cat not in names:
                f.add(member, f"unknown category {cat!r}{did_you_mean(cat, names)}; categories "
                              f"are {', '.join(names)}")
                continue
            if cat in grouped:
                f.add(member, f"category {cat!r} is already in the group at line "
                              f"{grouped[cat].line}")
                continue
            grouped[cat] = member
            members.append(names.index(cat))
        if members:
            groups.append(tuple(members))
    return groups


def _positives(node: YMap | None, keys: tuple[str, ...], what: str, f: Fields,
               into: dict[str, float]) -> None:
    """``what.KEY: positive number`` for each of ``keys`` given in ``node``, into ``into``."""
    if node is None:
        return
    f.keys(node, keys, what)
    for key in keys:
        v = f.number(node.get(key), f"{what}.{key}", positive=True)
        if v is not None:
            into[key] = v


def _table(node: YMap, f: Fields, table: dict[str, dict[str, str]]) -> None:
    f.keys(node, BANDS, "table")
    for band, row in node.items():
        rnode = f.mapping(row, f"table.{band}")
        if band not in BANDS or rnode is None:
            continue
        f.keys(rnode, RELATIONS, f"table.{band}")
        for rel, lv in rnode.items():
            if rel not in RELATIONS:  # reported by keys(); its value only needs to be text
                f.text(lv, f"table.{band}.{rel}")
                continue
            level = f.choice(lv, LEVELS, f"table.{band}.{rel}", noun="level")
            if level is not None:
                table[band][rel] = level


def parse_context(doc: YNode) -> ContextModel:
    """A :class:`ContextModel` from a positioned YAML document; raises SourceFileError."""
    doc = top_mapping(doc, "expected a context (a mapping),")
    f = Fields(EXPECTED)
    f.keys(doc, KEYS, "context")
    name = f.text(doc.get("context"), "context") or "context"
    prior = f.text(doc.get("prior"), "prior") or "designed potentials (synthetic)"
    cat_node = doc.get("categories")
    names: list[str] = []
    objects: list[tuple[str, ...]] = []
    if cat_node is None:
        f.add(doc, "a context needs 'categories'")
    else:
        names, objects = _categories(cat_node, f)
    gnode = doc.get("groups")
    groups = _groups(gnode, names, f) if gnode is not None else []
    levels = dict(DEFAULT_LEVELS)
    _positives(f.mapping(doc.get("levels"), "levels"), LEVELS, "levels", f, levels)
    bands = dict(zip(BAND_KEYS, DEFAULT_BANDS, strict=True))
    bnode = f.mapping(doc.get("bands"), "bands")
    _positives(bnode, BAND_KEYS, "bands", f, bands)
    if bnode is not None and bands["near"] > bands["medium"]:
        f.add(bnode, f"bands: near ({bands['near']}) must not exceed medium ({bands['medium']})")
    table = {b: dict(THESIS_TABLE[b]) for b in BANDS}
    tnode = f.mapping(doc.get("table"), "table")
    if tnode is not None:
        _table(tnode, f, table)
    free = {"free": 1.3, "object": 1.3}
    _positives(f.mapping(doc.get("free"), "free"), FREE_KEYS, "free", f, free)
    f.check()
    return ContextModel(tuple(names), tuple(groups), levels, (bands["near"], bands["medium"]),
                        table, free["free"], free["object"],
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
