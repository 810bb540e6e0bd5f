"""A tree as a Graphviz DOT graph (``bt-clutter render -o tree.dot|svg|png|pdf``).

Every node gets its own quoted ID (``"n0"``, ``"n1"``, ...) and its name only
as a label: py_trees' ``dot_tree`` uses names as IDs, so two nodes of one name
merge and a name with ``:`` becomes an ID with a port (``observe:tabletop`` ->
``observe``). The tree's ``doc:`` is the graph's caption.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import py_trees

from bt_clutter.snapshot import params_text

_SHAPES = {  # as py_trees draws them
    py_trees.composites.Sequence: ("box", "orange"),
    py_trees.composites.Selector: ("octagon", "cyan"),
    py_trees.composites.Parallel: ("parallelogram", "gold"),
    py_trees.decorators.Decorator: ("ellipse", "ghostwhite"),
    py_trees.composites.Composite: ("box3d", "orange"),
}


def quote(text: str) -> str:
    """A DOT string literal."""
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _style(node: py_trees.behaviour.Behaviour) -> tuple[str, str]:
    for cls, style in _SHAPES.items():
        if isinstance(node, cls):
            return style
    return ("ellipse", "gray90")


def preorder(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """The root, then each child's subtree in order."""
    out, stack = [], [root]
    while stack:
        node = stack.pop()
        out.append(node)
        stack.extend(reversed(list(getattr(node, "children", []))))
    return out


def tree_dot(root: py_trees.behaviour.Behaviour, name: str = "tree", doc: str = "",
             types: Mapping[int, str] | None = None,
             params: Mapping[int, Mapping[str, Any]] | None = None) -> str:
    """DOT text of the tree under ``root``; ``types`` maps ``id(node)`` to its YAML type,
    ``params`` to its parameters as loaded (a third line of the label)."""
    ids: dict[int, str] = {}
    lines = [f"digraph {quote(name)} {{",
             '  fontname="sans";', "  ordering=out;", "  labelloc=t;", "  labeljust=l;"]
    if doc:
        lines.append(f"  label={quote(' '.join(doc.split()))};")
    lines.append('  node [fontname="sans", fontsize=11, style=filled];')
    nodes = preorder(root)
    for index, node in enumerate(nodes):
        ids[id(node)] = f"n{index}"
    for node in nodes:
        shape, color = _style(node)
        kind = (types or {}).get(id(node), "")
        label = " ".join(str(node.name).split())
        values = params_text((params or {}).get(id(node)) or {}, label)
        if kind and kind not in (label, label.split(":")[0]):
            label += f"\n({kind})"
        if values:
            label += f"\n{values}"
        lines.append(f"  {quote(ids[id(node)])} [label={quote(label)}, shape={shape}, "
                     f"fillcolor={quote(color)}];")
    for node in nodes:
        for child in getattr(node, "children", []):
            lines.append(f"  {quote(ids[id(node)])} -> {quote(ids[id(child)])};")
    lines.append("}")
    return "\n".join(lines) + "\n"
