"""Reading the fields of scene files: numbers, whole numbers, names from a list, known keys.

Shared by the tabletop scene files (:mod:`bt_clutter.sim.scene_file`) and the
shelf scene files (:mod:`bt_clutter.sim.shelf_scene_file`), so both report
problems the same way: each reader appends a positioned
:class:`~bt_clutter.yamlsrc.Problem` (``FILE:LINE:COL``) to ``out`` and returns
None, so that every problem of a file is collected before one
:class:`~bt_clutter.yamlsrc.SourceFileError` is raised.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from bt_clutter.yamlsrc import Problem, YList, YMap, YNode, YScalar, did_you_mean


def suggest(word: str, choices: Sequence[str]) -> str:
    """The project's did-you-mean, then every known choice (scene files list few)."""
    return f"{did_you_mean(word, choices)}; known: {', '.join(choices)}"


def check_keys(node: YMap, known: dict[str, str], what: str, out: list[Problem]) -> None:
    for key in node.entries:
        if key not in known:
            out.append(node.key_node(key).problem(f"unknown key {key!r} in {what}"
                                                  + suggest(key, list(known))))


def read_number(node: YNode | None, what: str, out: list[Problem]) -> float | None:
    if node is None:
        return None
    value = node.plain() if isinstance(node, YScalar) else None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        shown = repr(value) if isinstance(node, YScalar) else f"a {node.kind}"
        out.append(node.problem(f"{what} must be a number, got {shown}"))
        return None
    return float(value)


def read_integer(node: YNode | None, what: str, out: list[Problem], minimum: int = 0) -> int | None:
    if node is None:
        return None
    value = node.plain() if isinstance(node, YScalar) else None
    if isinstance(value, bool) or not isinstance(value, int):
        shown = repr(value) if isinstance(node, YScalar) else f"a {node.kind}"
        out.append(node.problem(f"{what} must be a whole number, got {shown}"))
        return None
    if value < minimum:
        out.append(node.problem(f"{what} must be at least {minimum}, got {value}"))
        return None
    return value


def read_choice(node: YNode | None, choices: Sequence[str], what: str, out: list[Problem]) -> str | None:
    if node is None:
        return None
    value = node.plain() if isinstance(node, YScalar) else None
    if not isinstance(value, str):
        shown = repr(value) if isinstance(node, YScalar) else f"a {node.kind}"
        out.append(node.problem(f"{what} must be one of {', '.join(choices)}, got {shown}"))
        return None
    if value not in choices:
        out.append(node.problem(f"unknown {what} {value!r}" + suggest(value, choices)))
        return None
    return value


def read_choices(node: YNode | None, choices: Sequence[str], what: str,
           out: list[Problem]) -> list[str] | None:
    if node is None:
        return None
    if not isinstance(node, YList) or not node.items:
        out.append(node.problem(f"{what}s must be a non-empty list"))
        return None
    names = [read_choice(item, choices, what, out) for item in node.items]
    return None if any(n is None for n in names) else [n for n in names if n is not None]


def read_bool(node: YNode | None, what: str, out: list[Problem]) -> bool | None:
    if node is None:
        return None
    value = node.plain() if isinstance(node, YScalar) else None
    if not isinstance(value, bool):
        shown = repr(value) if isinstance(node, YScalar) else f"a {node.kind}"
        out.append(node.problem(f"{what} must be true or false, got {shown}"))
        return None
    return value


def read_text(node: YNode | None, what: str, out: list[Problem]) -> str | None:
    if node is None:
        return None
    value = node.plain() if isinstance(node, YScalar) else None
    if not isinstance(value, str) or not value:
        shown = repr(value) if isinstance(node, YScalar) else f"a {node.kind}"
        out.append(node.problem(f"{what} must be text, got {shown}"))
        return None
    return value
