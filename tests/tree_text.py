"""Tree files the tests write: the clock world with the scripted primitive."""

from __future__ import annotations

import textwrap


def clock_tree_text(root: str, slot: str = "work", tree: str = "t") -> str:
    """A tree ``tree`` on the clock world with ``testing.scripted`` bound to ``slot``;
    ``root`` is the YAML under ``root:`` (dedented)."""
    body = textwrap.indent(textwrap.dedent(root).strip("\n"), "  ")
    return (f"tree: {tree}\nworld: clock\nprimitives: {{{slot}: testing.scripted}}\n"
            f"root:\n{body}\n")
