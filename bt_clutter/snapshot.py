"""A tree drawn as text: each node with its status, type and (when it matters) its message.

    ✕ sort until the table is clear  (repeat_until)  — no progress possible: ...
    ├── ✓ sequence
    │   ├── ✓ observe:tabletop
    │   └── ✕ table_clear  — 18 bricks on the table
    └── * one round  (sequence)

Marks: ``*`` running, ``✓`` success, ``✕`` failure, ``-`` not ticked (invalid).
A node's feedback message is shown only while it explains the status (FAILURE:
why; RUNNING: what it is doing): py_trees keeps a message after the node
recovers, which would show a stale reason next to a success. Composites and
decorators are drawn with their children whatever their class (py_trees' own
display draws a composite it does not know, such as ``repeat_until``, as a leaf).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import py_trees
from py_trees.common import Status

MARKS = {Status.RUNNING: "*", Status.SUCCESS: "✓", Status.FAILURE: "✕", Status.INVALID: "-"}


def _type_name(node: py_trees.behaviour.Behaviour) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", type(node).__name__).lower()


def value_text(value: Any) -> str:
    """A parameter value as a tree file would write it (``true``, ``0.074``, ``[a, b]``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {value_text(v)}" for k, v in value.items()) + "}"
    return " ".join(str(value).split())


def params_text(params: Mapping[str, Any], name: str = "") -> str:
    """``attempts=3, seconds=20``: a node's parameters, leaving out what its name
    already shows (a primitive's slot, an observe's pipeline)."""
    shown = []
    for key, value in params.items():
        text = value_text(value)
        if f"{key}={text}" in name:
            continue
        if isinstance(value, str) and text in (name, name.split("(")[0],
                                               name.split(":")[-1], name.split(":")[0]):
            continue
        shown.append(f"{key}={text}")
    return ", ".join(shown)


def substitute_text(text: str, params: Mapping[str, Any]) -> str:
    """``text`` (a tree's ``doc:``) with each ``$name`` of a tree parameter replaced by
    its value, as the loader substitutes values."""
    def value(match: re.Match[str]) -> str:
        name = match.group(1)
        return value_text(params[name]) if name in params else match.group(0)

    return re.sub(r"\$([A-Za-z_][A-Za-z0-9_]*)", value, text)


def render_tree(root: py_trees.behaviour.Behaviour, types: Mapping[int, str] | None = None,
                show_status: bool = True, width: int = 160,
                params: Mapping[int, Mapping[str, Any]] | None = None) -> str:
    """The tree under ``root`` as indented text; ``types`` maps ``id(node)`` to the
    node's YAML type (shown after its name when they differ), ``params`` to its
    parameters as loaded (shown after the type: ``retry attempts=3``)."""
    lines: list[str] = []

    def label(node: py_trees.behaviour.Behaviour) -> str:
        kind = (types or {}).get(id(node)) or _type_name(node)
        name = " ".join(str(node.name).split())
        tail = "" if kind in (name, name.split(":")[0]) else kind
        values = params_text((params or {}).get(id(node)) or {}, name)
        tail = f"{tail} {values}".strip()
        text = f"{name}  ({tail})" if tail else name
        if show_status:
            text = f"{MARKS.get(node.status, '?')} {text}"
            if node.status in (Status.FAILURE, Status.RUNNING) and node.feedback_message:
                text += f"  — {' '.join(str(node.feedback_message).split())}"
        return text if len(text) <= width else text[: width - 1] + "…"

    def walk(node: py_trees.behaviour.Behaviour, prefix: str, last: bool, top: bool) -> None:
        if top:
            lines.append(label(node))
            child_prefix = ""
        else:
            lines.append(prefix + ("└── " if last else "├── ") + label(node))
            child_prefix = prefix + ("    " if last else "│   ")
        children = list(getattr(node, "children", []))
        for index, child in enumerate(children):
            walk(child, child_prefix, index == len(children) - 1, False)

    walk(root, "", True, True)
    return "\n".join(lines)
