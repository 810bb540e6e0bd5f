"""Typed parameters of node types, primitives, worlds and trees, checked when a tree loads.

    >>> p = Param(float, 0.05, doc="push distance in metres")
    >>> p.check(0.1)
    >>> p.check("far")
    'expected a number, got string "far"'
    >>> print(Param(str, "success", choices=("success", "failure")).check("sucess"))
    expected one of 'success', 'failure', got string "sucess" (did you mean 'success'?)

A tree's own ``params:`` are typed too (:func:`declared_param`): by their
default's type, or by an explicit ``{default: 2, type: int}``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from bt_clutter.yamlsrc import did_you_mean

REQUIRED: Any = object()


class NodeRef:
    """Type of a parameter whose value is a node (a subtree), built by the loader."""


class ParamError(ValueError):
    """Raised by a node builder about one of its parameters, so the loader can point at it.

    ``index`` names an element of a list parameter (e.g. the bad entry of a queue).
    """

    def __init__(self, param: str, message: str, index: int | None = None) -> None:
        super().__init__(message)
        self.param = param
        self.index = index


_TYPE_NAMES = {
    bool: "a boolean",
    int: "an integer",
    float: "a number",
    str: "a string",
    NodeRef: "a node",
    list: "a list",
    dict: "a mapping",
}

# Names of types in a tree's ``params: {x: {type: ...}}``.
TYPE_WORDS: dict[str, type] = {"int": int, "float": float, "number": float, "str": str,
                               "string": str, "bool": bool, "list": list, "mapping": dict,
                               "dict": dict, "any": object}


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


def _is(value: Any, t: type) -> bool:
    if t is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if t is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, t)


def json_value(value: Any) -> Any:
    """``value`` as plain JSON data: floats without binary noise (0.255, not
    0.25500000000000006), tuples as lists, anything else as its string."""
    if isinstance(value, bool) or value is None or isinstance(value, str | int):
        return value
    if isinstance(value, float):
        return float(f"{value:.12g}") if math.isfinite(value) else str(value)
    if isinstance(value, list | tuple):
        return [json_value(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): json_value(v) for k, v in value.items()}
    return str(value)


@dataclass(frozen=True)
class Param:
    """One parameter: its type, default (``REQUIRED`` if none) and doc.

    ``choices`` restricts the value; ``item_choices`` restricts every element
    of a list; ``minimum``/``maximum`` bound a number.
    """

    type: type | tuple[type, ...] = object
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple[Any, ...] | None = None
    nullable: bool = False
    item_choices: tuple[Any, ...] | None = None
    minimum: float | None = None
    maximum: float | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def type_name(self) -> str:
        types = self.type if isinstance(self.type, tuple) else (self.type,)
        names = [_TYPE_NAMES.get(t, "anything" if t is object else getattr(t, "__name__", str(t)))
                 for t in types]
        return " or ".join(names)

    def check(self, value: Any) -> str | None:
        """Return an error message for a bad value, or None when it is fine."""
        if value is None and (self.nullable or self.default is None):
            return None
        if self.type is not object:
            types = self.type if isinstance(self.type, tuple) else (self.type,)
            if not any(_is(value, t) for t in types):
                return f"expected {self.type_name()}, got {describe(value)}"
        if self.choices is not None and value not in self.choices:
            return choice_error(value, self.choices)
        if self.minimum is not None and _is(value, float) and value < self.minimum:
            return f"must be at least {self.minimum:g}, got {value}"
        if self.maximum is not None and _is(value, float) and value > self.maximum:
            return f"must be at most {self.maximum:g}, got {value}"
        return None

    def check_item(self, item: Any) -> str | None:
        """Error message for one element of a list parameter, or None."""
        if self.item_choices is not None and item not in self.item_choices:
            return choice_error(item, self.item_choices)
        return None

    def default_text(self) -> str:
        return "required" if self.required else repr(self.default)


def choice_error(value: Any, choices: tuple[Any, ...]) -> str:
    allowed = ", ".join(repr(c) for c in choices)
    hint = did_you_mean(value, [c for c in choices if isinstance(c, str)]) \
        if isinstance(value, str) else ""
    return f"expected one of {allowed}, got {describe(value)}{hint}"


def declared_param(value: Any) -> tuple[Any, Param] | str:
    """A tree ``params:`` entry -> (default, its Param), or an error message.

    ``2`` is an integer parameter defaulting to 2; ``{default: 2.5, type: float,
    doc: ...}`` declares it explicitly; a null default accepts anything.
    """
    if isinstance(value, dict) and value and set(value) <= {"default", "type", "doc", "choices"} \
            and ("type" in value or "default" in value):
        default = value.get("default")
        word = value.get("type")
        if word is None:
            ptype: type = _type_of(default)
        elif not isinstance(word, str) or word not in TYPE_WORDS:
            return (f"unknown parameter type {word!r}{did_you_mean(str(word), TYPE_WORDS)}; "
                    f"use one of {', '.join(TYPE_WORDS)}")
        else:
            ptype = TYPE_WORDS[word]
        choices = value.get("choices")
        if choices is not None and not isinstance(choices, list):
            return "'choices' must be a list of allowed values"
        param = Param(ptype, default, str(value.get("doc") or ""),
                      tuple(choices) if choices else None, nullable=True)
        if default is not None:
            error = param.check(default)
            if error:
                return f"default {error}"
        return default, param
    return value, Param(_type_of(value), value, nullable=True)


def _type_of(value: Any) -> type:
    if isinstance(value, bool):
        return bool
    if isinstance(value, int):
        return int
    if isinstance(value, float):
        return float
    if isinstance(value, str):
        return str
    if isinstance(value, list):
        return list
    if isinstance(value, dict):
        return dict
    return object
