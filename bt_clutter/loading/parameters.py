"""Parameters: a tree file's ``params:`` with their overrides, ``$name`` substitution,
and checking a node's (or a world's) values against its declared :class:`Param` s.

Problems about one value point at the value, about a name at its key, about the
whole node (a missing parameter) at the node's type.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bt_clutter.loading.source import mapping
from bt_clutter.loading.state import BAD, LoadState, cli_node
from bt_clutter.params import REQUIRED, Param, declared_param
from bt_clutter.yamlsrc import YList, YMap, YNode, YScalar, did_you_mean


def tree_params(state: LoadState, doc: YMap, path: Path, overrides: Mapping[str, Any],
                top: bool, at: YNode | None = None) -> dict[str, Any]:
    """The file's parameters with ``overrides`` applied, each typed by its declaration."""
    section = mapping(state, doc, "params")
    params: dict[str, Any] = {}
    specs: dict[str, Param] = {}
    for key, node in section.items() if section is not None else ():
        declared = declared_param(node.plain())
        if isinstance(declared, str):
            state.problems.append(node.problem(f"parameter {key!r}: {declared}"))
            continue
        params[key], specs[key] = declared
    for key, value in overrides.items():
        where = at or doc
        if top:
            where = cli_node()
        if key not in params:
            state.problems.append(where.problem(
                (f"--param {key}: " if top else "")
                + f"{path.name} has no parameter {key!r}{did_you_mean(key, params)}"
                + (f"; it takes {', '.join(params)}" if params else "; it takes none")))
            continue
        spec = specs[key]
        if spec.type is str and isinstance(value, int | float) and not isinstance(value, bool):
            value = str(value)  # command-line text that happened to look like a number
        error = spec.check(value)
        if error:
            state.problems.append(where.problem(
                (f"--param {key}: " if top else "") + f"{path.name}: parameter {key!r} {error}"
                + (f" (declared {spec.type_name()} by its default {spec.default!r})"
                   if "expected" in error and spec.default is not None else "")))
            continue
        params[key] = value
    return params


def substitute(state: LoadState, node: YNode, params: Mapping[str, Any]) -> Any:
    """Plain value of ``node`` with ``$name`` strings replaced by parameters."""
    if isinstance(node, YScalar):
        value = node.value
        if isinstance(value, str) and value.startswith("$") and len(value) > 1:
            name = value[1:]
            if name in params:
                return params[name]
            state.problems.append(node.problem(
                f"unknown parameter {value!r}{did_you_mean(name, params)}"
                + (f"; the tree's params are {', '.join(params)}" if params else
                   "; the tree has no params section")))
            return BAD
        return value
    if isinstance(node, YList):
        return [substitute(state, i, params) for i in node]
    if isinstance(node, YMap):
        return {k: substitute(state, v, params) for k, v in node.items()}
    return None


def check_params(state: LoadState, specs: Mapping[str, Param], values: Mapping[str, YNode],
                 at: YNode, what: str, params: Mapping[str, Any], open_params: bool = False,
                 fill_defaults: bool = True, whole: YNode | None = None) -> dict[str, Any]:
    """Check ``values`` against ``specs``; problems about one value point at it,
    problems about the whole node (a missing parameter) at ``whole``."""
    result: dict[str, Any] = {}
    whole = whole or at
    for key, vnode in values.items():
        if key not in specs:
            if open_params:
                result[key] = substitute(state, vnode, params)
                continue
            known = ", ".join(specs) if specs else "none"
            knode = at.key_node(key) if isinstance(at, YMap) else vnode
            state.problems.append(knode.problem(
                f"{what} has no parameter {key!r}{did_you_mean(key, specs)}; its parameters: {known}"))
            continue
        value = substitute(state, vnode, params)
        if value is BAD:
            continue
        error = specs[key].check(value)
        if error:
            state.problems.append(vnode.problem(f"{what}: parameter {key!r} {error}"))
            continue
        if isinstance(value, list) and not check_items(state, specs[key], key, value, vnode, what):
            continue
        result[key] = value
    for key, spec in specs.items():
        if key in result or key in values:
            continue
        if spec.required:
            state.problems.append(whole.problem(
                f"{what} needs parameter {key!r} ({spec.type_name()}"
                + (f": {spec.doc}" if spec.doc else "") + ")"))
        elif fill_defaults:
            result[key] = spec.default
    return result


def check_items(state: LoadState, spec: Param, key: str, value: list, vnode: YNode,
                what: str) -> bool:
    """Check each element of a list parameter, pointing at the bad one."""
    ok = True
    for index, item in enumerate(value):
        error = spec.check_item(item)
        if error:
            where = vnode.items[index] if isinstance(vnode, YList) and index < len(vnode) else vnode
            state.problems.append(where.problem(f"{what}: {key}[{index}] {error}"))
            ok = False
    return ok


def check_extra_params(state: LoadState, params: dict[str, Any], fixed: set[str],
                       specs: Mapping[str, Param], owner: str, at: YNode, whole: YNode) -> None:
    """Check a node's parameters beyond its own (``fixed``) against ``specs`` of what it
    runs (a primitive's, a pipeline's), named ``owner``; fill their defaults in ``params``."""
    for key in list(params):
        if key in fixed:
            continue
        knode = at.key_node(key) if isinstance(at, YMap) else at
        if key not in specs:
            known = ", ".join(specs) if specs else "none"
            state.problems.append(knode.problem(
                f"{owner} has no parameter {key!r}{did_you_mean(key, specs)}; its parameters: {known}"))
            continue
        error = specs[key].check(params[key])
        if error:
            vnode = at.get(key) if isinstance(at, YMap) else None
            state.problems.append((vnode or knode).problem(f"{owner}: parameter {key!r} {error}"))
    for key, spec in specs.items():
        if key not in params:
            if spec.default is REQUIRED:
                state.problems.append(whole.problem(f"{owner} needs parameter {key!r}"))
            else:
                params[key] = spec.default
