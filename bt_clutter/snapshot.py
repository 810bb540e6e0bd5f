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

import py_trees
from py_trees.common import Status

MARKS = {Status.RUNNING: "*", Status.SUCCESS: "✓", Status.FAILURE: "✕", Status.INVALID: "-"}


def _type_name(node: py_trees.behaviour.Behaviour) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", type(node).__name__).lower()


def render_tree(root: py_trees.behaviour.Behaviour, types: Mapping[int, str] | None = None,
                show_status: bool = True, width: int = 160) -> str:
    """The tree under ``root`` as indented text; ``types`` maps ``id(node)`` to the
    node's YAML type (shown after its name when they differ)."""
    lines: list[str] = []

    def label(node: py_trees.behaviour.Behaviour) -> str:
        kind = (types or {}).get(id(node)) or _type_name(node)
        name = " ".join(str(node.name).split())
        text = name if kind in (name, name.split(":")[0]) else f"{name}  ({kind})"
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
