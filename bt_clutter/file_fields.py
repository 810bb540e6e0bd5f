"""Typed fields of positioned YAML files: the one field checker every file kind uses.

Tabletop scene files (:mod:`bt_clutter.sim.scene_file`), shelf scene files
(:mod:`bt_clutter.sim.shelf_scene_file`), grid files (:mod:`bt_clutter.sim.grid_file`)
and context files (:mod:`bt_clutter.cooccurrence.context_file`) are read by
:func:`bt_clutter.yamlsrc.load_yaml_file` (bounded size, plain YAML) and their
fields checked by one :class:`Fields`. Each getter
returns the value, or appends a positioned :class:`~bt_clutter.yamlsrc.Problem`
(``FILE:LINE:COL``) and returns None, so every problem of a file is collected
before :meth:`Fields.check` raises them as one
:class:`~bt_clutter.yamlsrc.SourceFileError`. A missing field (``node`` is
None) is no problem here: the caller knows whether it is required.

Numbers are checked before they become floats: YAML integers are Python's
unbounded ints, so a 401-digit ``x:`` is a positioned "must be a number"
rather than an ``OverflowError``.

The file kinds word their problems two ways (:data:`MUST` for scene files,
:data:`EXPECTED` for grid and context files), kept as users and docs know them::

    >>> from bt_clutter.yamlsrc import loads
    >>> doc = loads("x: near\\nrows: 20\\n", "f.yaml")
    >>> f = Fields(MUST)
    >>> f.number(doc.get("x"), "x (metres)") is None, str(f.problems[0])
    (True, "f.yaml:1:4: x (metres) must be a number, got 'near'")
    >>> g = Fields(EXPECTED)
    >>> g.integer(doc.get("rows"), "rows", lo=1, hi=16), str(g.problems[0])
    (None, 'f.yaml:2:7: rows: expected 1..16, got 20')
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Container, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Generic, TypeVar

from bt_clutter import yamlsrc
from bt_clutter.yamlsrc import (
    MAX_INT,
    Problem,
    SourceFileError,
    YList,
    YMap,
    YNode,
    YScalar,
    did_you_mean,
)

T = TypeVar("T")
# Integers longer than this are shown by their length, not their digits.
SHOWN_DIGITS = 24


@dataclass(frozen=True)
class Wording:
    """How one family of file kinds phrases a field problem.

    ``must``: ``"x (metres) must be a number, got 'near'"`` and ``"unknown key 'k'
    in a brick (did you mean ...); known: ..."``; otherwise ``"rows: expected an
    integer, got 'a'"`` and ``"unknown levels key 'k' (did you mean ...); expected
    one of ..."``.
    """

    must: bool

    def wrong(self, what: str, expected: str, got: str) -> str:
        return f"{what} must be {expected}, got {got}" if self.must else \
            f"{what}: expected {expected}, got {got}"

    def unknown_key(self, key: str, what: str | None, hint: str, known: Sequence[str]) -> str:
        if self.must:
            return f"unknown key {key!r} in {what}{hint}; known: {', '.join(known)}"
        return f"unknown {what + ' ' if what else ''}key {key!r}{hint}; expected one of " \
               f"{', '.join(known)}"

    def unknown_name(self, value: str, what: str, noun: str, hint: str,
                     known: Sequence[str]) -> str:
        if self.must:
            return f"unknown {noun} {value!r}{hint}; known: {', '.join(known)}"
        return f"{what}: unknown {noun} {value!r}{hint}; expected one of {', '.join(known)}"

    def shown(self, node: YNode) -> str:
        """What a wrong value is called in a message: its repr, or its kind."""
        if isinstance(node, YScalar) and node.value is not None:
            value = node.value
            if isinstance(value, int) and not isinstance(value, bool) \
                    and len(str(abs(value))) > SHOWN_DIGITS:
                return f"an integer of {len(str(abs(value)))} digits"
            return repr(value)
        if self.must:
            return repr(None) if isinstance(node, YScalar) else f"a {node.kind}"
        return node.kind


MUST = Wording(must=True)
EXPECTED = Wording(must=False)


def suggest(word: str, choices: Sequence[str]) -> str:
    """The project's did-you-mean, then every known choice (files list few)."""
    return f"{did_you_mean(word, choices)}; known: {', '.join(choices)}"


def is_number(value: object) -> bool:
    """A finite YAML number (bools excluded), judged without converting to float:
    an int beyond the float range is not one."""
    if isinstance(value, bool):
        return False
    if isinstance(value, int):
        return -sys.float_info.max <= value <= sys.float_info.max
    return isinstance(value, float) and value - value == 0.0  # excludes inf and nan


@dataclass
class Fields:
    """The problems of one file so far, and typed getters that add to them."""

    wording: Wording = MUST
    problems: list[Problem] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.problems)

    def add(self, node: YNode, message: str) -> None:
        self.problems.append(node.problem(message))

    def wrong(self, node: YNode, what: str, expected: str) -> None:
        """``what`` must be ``expected``, got what ``node`` holds."""
        self.add(node, self.wording.wrong(what, expected, self.wording.shown(node)))

    def once(self, node: YNode, value: object, seen: Container[object], what: str) -> bool:
        """Whether ``value`` is not in ``seen`` yet; else the problem "``what`` is listed
        twice" at ``node``."""
        if value in seen:
            self.add(node, f"{what} is listed twice")
            return False
        return True

    def check(self) -> None:
        """Raise every problem collected so far as one SourceFileError."""
        if self.problems:
            raise SourceFileError(self.problems)

    # ------------------------------------------------------------------ structure

    def keys(self, node: YMap, known: Iterable[str], what: str | None) -> None:
        """Every key of ``node`` must be one of ``known`` (a did-you-mean if not)."""
        names = list(known)
        for key in node.entries:
            if key not in names:
                self.add(node.key_node(key),
                         self.wording.unknown_key(key, what, did_you_mean(key, names), names))

    def items(self, node: YNode, what: str, least: str) -> list[YNode]:
        """The items of the non-empty list ``what`` ("bricks"); ``least`` says what an
        empty one lacks ("one brick")."""
        if not isinstance(node, YList):
            self.add(node, f"{what} must be a list of {what}, got {node.kind}")
            return []
        if not node.items:
            self.add(node, f"{what} is empty; list at least {least}")
        return node.items

    def mapping(self, node: YNode | None, what: str) -> YMap | None:
        if node is None or isinstance(node, YMap):
            return node
        self.add(node, self.wording.wrong(what, "a mapping", node.kind))
        return None

    # ------------------------------------------------------------------ scalars
    # Each getter: None for an absent field (node None), else the value or, with a
    # problem added, None.

    def _value(self, node: YNode, what: str, expected: str, ok: Callable[[Any], bool]) -> Any:
        """The scalar ``node`` holds when ``ok(value)``; otherwise a problem and None."""
        value = node.value if isinstance(node, YScalar) else None
        if ok(value):
            return value
        self.wrong(node, what, expected)
        return None

    def number(self, node: YNode | None, what: str, *, positive: bool = False) -> float | None:
        """A finite number (``positive``: above 0), range-checked before float()."""
        if node is None:
            return None
        value = self._value(node, what, "a positive number" if positive else "a number",
                            lambda v: is_number(v) and (not positive or v > 0))
        return None if value is None else float(value)

    def integer(self, node: YNode | None, what: str, *, lo: int | None = None,
                hi: int | None = None) -> int | None:
        """A whole number in ``lo..hi`` (either bound may be open)."""
        if node is None:
            return None
        value = self._value(node, what, "a whole number" if self.wording.must else "an integer",
                            lambda v: isinstance(v, int) and not isinstance(v, bool))
        if value is None:
            return None
        # an unbounded field (a seed) still fits 64 bits: numpy refuses more, floats lose it
        if lo is None or hi is None:
            value = self._value(node, what, f"a whole number within ±{MAX_INT}",
                                lambda v: abs(v) <= MAX_INT)
        if value is None:
            return None
        bounds = f"{lo}..{hi}" if lo is not None and hi is not None else \
            f"at least {lo}" if lo is not None else f"at most {hi}"
        return self._value(node, what, bounds, lambda v: (lo is None or v >= lo)
                           and (hi is None or v <= hi))

    def boolean(self, node: YNode | None, what: str) -> bool | None:
        if node is None:
            return None
        return self._value(node, what, "true or false",
                           lambda v: isinstance(v, bool))

    def text(self, node: YNode | None, what: str) -> str | None:
        """Non-empty text (grid and context files: surrounding spaces stripped)."""
        if node is None:
            return None
        strip = not self.wording.must
        value = self._value(node, what, "text" if self.wording.must else "a non-empty string",
                            lambda v: isinstance(v, str) and bool(v.strip() if strip else v))
        return value.strip() if strip and value is not None else value

    def choice(self, node: YNode | None, choices: Sequence[str], what: str,
               noun: str | None = None) -> str | None:
        """One of ``choices``; ``noun`` names the kind of thing in "unknown NOUN 'x'"."""
        if node is None:
            return None
        value = self._value(node, what, f"one of {', '.join(choices)}",
                            lambda v: isinstance(v, str))
        if value is None:
            return None
        value = value if self.wording.must else value.strip()
        if value not in choices:
            self.add(node, self.wording.unknown_name(value, what, noun or what,
                                                     did_you_mean(value, choices), choices))
            return None
        return value

    def choices(self, node: YNode | None, choices: Sequence[str], what: str) -> list[str] | None:
        """A non-empty list of ``choices`` (``what`` names one item)."""
        if node is None:
            return None
        if not isinstance(node, YList) or not node.items:
            self.add(node, f"{what}s must be a non-empty list")
            return None
        names = [self.choice(item, choices, what) for item in node.items]
        return None if any(n is None for n in names) else [n for n in names if n is not None]


def top_mapping(doc: YNode, what: str) -> YMap:
    """The document's top-level mapping; anything else is a SourceFileError at its start,
    ``what`` then ``got KIND`` ("a scene file must be a mapping with bricks: or
    generate:, got list")."""
    if not isinstance(doc, YMap):
        raise SourceFileError([doc.problem(f"{what} got {doc.kind}")])
    return doc


@dataclass
class SceneFile(Generic[T]):
    """A scene file read by :func:`read_scene_file`: its items and name, and the
    document and problems so far for the fields only its kind has."""

    doc: YMap
    fields: Fields
    name: str
    items: list[T]
    generate: dict[str, Any] | None  # the generator's arguments; None for a listed scene


def read_scene_file(
    path: str | Path, what: str, key: str, top_keys: Iterable[str],
    listed: Callable[[YNode, Fields], list[T]],
    generated: Callable[[YNode, Fields], tuple[list[T], dict[str, Any]]],
) -> SceneFile[T]:
    """A scene file (``what``: "a scene file"): a mapping of ``top_keys``, its ``name``
    (default: the file name without .yaml) and items either listed under ``key`` or
    asked of its generator (``generate:``), not both. The caller reads its own
    fields, then calls ``fields.check()``."""
    doc = top_mapping(yamlsrc.load_yaml_file(path),
                      f"{what} must be a mapping with {key}: or generate:,")
    f = Fields(MUST)
    f.keys(doc, top_keys, what)
    name = f.text(doc.get("name"), "name") or Path(path).stem
    items: list[T] = []
    args: dict[str, Any] | None = None
    if key in doc and "generate" in doc:
        f.add(doc.key_node("generate"), f"give either {key} or generate, not both")
    elif key in doc:
        items = listed(doc[key], f)
    elif "generate" in doc:
        items, args = generated(doc["generate"], f)
    else:
        f.add(doc, f"{what} needs {key}: (a list) or generate: (generator parameters)")
    return SceneFile(doc, f, name, items, args)
