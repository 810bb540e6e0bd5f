"""Typed parameters of node types, primitives, worlds and trees, checked when a tree loads.

    >>> p = Param(float, 0.05, doc="push distance in metres")
    >>> p.check(0.1)
    >>> p.check("far")
    'expected a number, got string "far"'
    >>> print(Param(str, "success", choices=("success", "failure")).check("sucess"))
    expected one of 'success', 'failure', got string "sucess" (did you mean 'success'?)

A node's or primitive's parameters are one frozen dataclass whose fields say
their defaults once; :func:`param` puts the range, doc, unit and choices in the
field's metadata, and :func:`params_of` turns the class into the ``Param`` list
the loader validates and ``bt-clutter nodes`` prints::

    >>> @dataclass(frozen=True)
    ... class NudgeParams:
    ...     distance: float = param(0.05, doc="how far", minimum=0.0, unit="m")
    >>> params_of(NudgeParams)["distance"].check(-1.0)
    'must be at least 0, got -1.0'
    >>> build_params(NudgeParams, {"distance": 1})
    NudgeParams(distance=1.0)

A field declared with :func:`group` nests another parameter dataclass whose
fields count as the owner's own (flat in a tree file): related settings stay
together in code without a second declaration.

A tree's own ``params:`` are typed too (:func:`declared_param`): by their
default's type, or by an explicit ``{default: 2, type: int}``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeVar, Union

from bt_clutter.yamlsrc import MAX_INT, did_you_mean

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
    if isinstance(value, int) and abs(value) > 10**20:
        return f"a {len(str(abs(value)))}-digit number"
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


def _finite(value: float | int) -> bool:
    if isinstance(value, int):
        return abs(value) <= MAX_INT
    return math.isfinite(value)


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
    of a list, and ``item_check`` (an element -> an error message or None) checks
    each one by rules of its own (the loader points at the bad element);
    ``minimum``/``maximum`` bound a number.
    """

    type: type | tuple[type, ...] = object
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple[Any, ...] | None = None
    nullable: bool = False
    item_choices: tuple[Any, ...] | None = None
    minimum: float | None = None
    maximum: float | None = None
    unit: str = ""  # e.g. "m", "m/s", "s": shown by ``bt-clutter nodes``
    item_check: Callable[[Any], str | None] | None = None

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
        if _is(value, float) and not _finite(value):  # NaN passes every bound; inf is no setting
            return f"expected a finite number, got {describe(value)}"
        if self.minimum is not None and _is(value, float) and value < self.minimum:
            return f"must be at least {self.minimum:g}, got {value}"
        if self.maximum is not None and _is(value, float) and value > self.maximum:
            return f"must be at most {self.maximum:g}, got {value}"
        return None

    def check_item(self, item: Any) -> str | None:
        """Error message for one element of a list parameter, or None."""
        if self.item_choices is not None and item not in self.item_choices:
            return choice_error(item, self.item_choices)
        if self.item_check is not None:
            return self.item_check(item)
        return None

    def default_text(self) -> str:
        return "required" if self.required else repr(self.default)

    def range_text(self) -> str:
        """``[0.002, 0.05] m``-style bounds and unit, or '' when it has neither."""
        if self.minimum is None and self.maximum is None:
            return self.unit
        lo = "" if self.minimum is None else f"{self.minimum:g}"
        hi = "" if self.maximum is None else f"{self.maximum:g}"
        return f"[{lo}, {hi}]" + (f" {self.unit}" if self.unit else "")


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
    # bool before int: a YAML boolean is no integer parameter.
    for t in (bool, int, float, str, list, dict):
        if isinstance(value, t):
            return t
    return object


# ----------------------------------------------------------------- parameter dataclasses

_PARAM = "bt_clutter.param"  # field metadata key: the field's _ParamInfo
_GROUP = "bt_clutter.group"  # field metadata key: the field nests a parameter dataclass

T = TypeVar("T")


@dataclass(frozen=True)
class _ParamInfo:
    doc: str
    minimum: float | None
    maximum: float | None
    unit: str
    choices: tuple[Any, ...] | None
    item_choices: tuple[Any, ...] | None
    item_check: Callable[[Any], str | None] | None = None


def param(default: Any = REQUIRED, *, doc: str = "", minimum: float | None = None,
          maximum: float | None = None, unit: str = "",
          choices: tuple[Any, ...] | None = None,
          item_choices: tuple[Any, ...] | None = None,
          item_check: Callable[[Any], str | None] | None = None) -> Any:
    """A dataclass field that is a parameter: its default (``REQUIRED``: none) and what
    ``Param`` says about it. The type comes from the field's annotation (``X | None``
    accepts null; ``Literal[...]`` gives the choices). ``item_check`` checks each
    element of a list parameter (an error message, or None when it is fine)."""
    info = _ParamInfo(doc, minimum, maximum, unit, choices, item_choices, item_check)
    metadata = {_PARAM: info}
    if default is REQUIRED:
        return dataclasses.field(metadata=metadata)
    if isinstance(default, list | dict | set):
        return dataclasses.field(default_factory=functools.partial(_copy, default),
                                 metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def _copy(value: Any) -> Any:
    return type(value)(value)


def group(cls: type[Any]) -> Any:
    """A field holding the parameter dataclass ``cls`` (its defaults): its parameters are
    the owner's own, flat in a tree file."""
    return dataclasses.field(default_factory=cls, metadata={_GROUP: True})


_HINTS: dict[type[Any], dict[str, Any]] = {}
_NAMES: dict[type[Any], frozenset[str]] = {}


def _hints(cls: type[Any]) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _param_type(hint: Any) -> tuple[type | tuple[type, ...], bool, tuple[Any, ...] | None]:
    """(Param type, nullable, choices) of a field annotation."""
    origin = typing.get_origin(hint)
    if origin is Union or origin is types.UnionType:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        nullable = len(args) < len(typing.get_args(hint))
        inner = [_param_type(a) for a in args]
        choices = inner[0][2] if len(inner) == 1 else None
        flat: list[type] = []
        for t, _, _ in inner:
            flat.extend(t if isinstance(t, tuple) else (t,))
        return (flat[0] if len(flat) == 1 else tuple(flat)), nullable, choices
    if origin is Literal:
        values = typing.get_args(hint)
        return _type_of(values[0]), False, values
    if origin in (list, tuple, Sequence):
        return list, False, None
    if origin in (dict, Mapping):
        return dict, False, None
    if hint is Any or not isinstance(hint, type):
        return object, False, None
    return hint, False, None


def _default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return REQUIRED


def params_of(cls: type[Any]) -> dict[str, Param]:
    """The ``Param`` of every parameter field of the dataclass ``cls`` (groups flattened),
    in declaration order: what the loader checks and ``bt-clutter nodes`` lists."""
    hints = _hints(cls)
    out: dict[str, Param] = {}
    for f in dataclasses.fields(cls):
        if f.metadata.get(_GROUP):
            for name, p in params_of(hints[f.name]).items():
                if name in out:
                    raise TypeError(f"{cls.__name__}: parameter {name!r} declared twice")
                out[name] = p
            continue
        info: _ParamInfo | None = f.metadata.get(_PARAM)
        if info is None:
            continue  # a setting, not a parameter a tree sets
        if f.name in out:
            raise TypeError(f"{cls.__name__}: parameter {f.name!r} declared twice")
        ptype, nullable, choices = _param_type(hints[f.name])
        out[f.name] = Param(ptype, _default(f), info.doc,
                            info.choices if info.choices is not None else choices,
                            nullable, info.item_choices, info.minimum, info.maximum, info.unit,
                            info.item_check)
    return out


def is_params_class(obj: Any) -> bool:
    """Whether ``obj`` is a parameter dataclass (as opposed to a dict of ``Param``)."""
    return isinstance(obj, type) and dataclasses.is_dataclass(obj)


def build_params(cls: type[T], values: Mapping[str, Any]) -> T:
    """An instance of the parameter dataclass ``cls`` from a tree's flat ``values``: a
    value given where set, the field's default elsewhere; integers become floats where
    the field is a float (YAML ``1`` for ``1.0``). A name ``cls`` does not declare is a
    TypeError (the loader reports those at their position first)."""
    unknown = set(values) - set(_field_names(cls))
    if unknown:
        raise TypeError(f"{cls.__name__} has no parameter {', '.join(sorted(unknown))}")
    return _build(cls, values)


def _field_names(cls: type[Any]) -> frozenset[str]:
    """Every field name of ``cls``, its groups' included (each unique: a flat value has one
    home)."""
    if cls not in _NAMES:
        hints = _hints(cls)
        names: set[str] = set()
        for f in dataclasses.fields(cls):
            inner = _field_names(hints[f.name]) if f.metadata.get(_GROUP) else {f.name}
            if names & inner:
                raise TypeError(f"{cls.__name__}: field {', '.join(sorted(names & inner))} "
                                "declared twice")
            names |= inner
        _NAMES[cls] = frozenset(names)
    return _NAMES[cls]


def _build(cls: type[T], values: Mapping[str, Any]) -> T:
    hints = _hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if f.metadata.get(_GROUP):
            kwargs[f.name] = _build(hints[f.name], values)
        elif f.name in values:
            value = values[f.name]
            if (isinstance(value, int) and not isinstance(value, bool)
                    and _param_type(hints[f.name])[0] is float):
                value = float(value)
            kwargs[f.name] = value
    return cls(**kwargs)
