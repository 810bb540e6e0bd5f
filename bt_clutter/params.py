"""Typed parameters of node types and primitives, checked when a tree loads.

    >>> p = Param(float, 0.05, doc="push distance in metres")
    >>> p.check(0.1)
    >>> p.check("far")
    'expected a number, got string "far"'
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

REQUIRED: Any = object()


class NodeRef:
    """Type of a parameter whose value is a node (a subtree), built by the loader."""

_TYPE_NAMES = {
    bool: "a boolean",
    int: "an integer",
    float: "a number",
    str: "a string",
    NodeRef: "a node",
    list: "a list",
    dict: "a mapping",
}


def describe(value: Any) -> str:
    """A short human description of a YAML value, for error messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"number {value}"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f'string "{shown}"'
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


@dataclass(frozen=True)
class Param:
    """One parameter: its type, default (``REQUIRED`` if none) and doc."""

    type: type | tuple[type, ...] = object
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple[Any, ...] | None = None
    nullable: bool = False

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def type_name(self) -> str:
        types = self.type if isinstance(self.type, tuple) else (self.type,)
        names = [_TYPE_NAMES.get(t, getattr(t, "__name__", str(t))) for t in types]
        return " or ".join(names)

    def check(self, value: Any) -> str | None:
        """Return an error message for a bad value, or None when it is fine."""
        if value is None and (self.nullable or self.default is None):
            return None
        if self.type is not object:
            types = self.type if isinstance(self.type, tuple) else (self.type,)
            ok = False
            for t in types:
                if t is float and isinstance(value, int | float) and not isinstance(value, bool) or t is int and isinstance(value, int) and not isinstance(value, bool) or t not in (int, float) and isinstance(value, t):
                    ok = True
            if not ok:
                return f"expected {self.type_name()}, got {describe(value)}"
        if self.choices is not None and value not in self.choices:
            allowed = ", ".join(repr(c) for c in self.choices)
            return f"expected one of {allowed}, got {describe(value)}"
        return None

    def default_text(self) -> str:
        return "required" if self.required else repr(self.default)
