"""Blackboard wiring: a file's initial ``blackboard:`` values and ``inputs:``, and the
check that every key a node reads is written by something.

    blackboard: {horizon: 1}     # initial values (the runner writes them first)
    inputs: [belief]             # keys that come from outside the tree

Keys are absolute once a node's context resolved them (subtree scopes, remaps).
A subtree's ``inputs:`` are the including tree's to provide. Each unwritten key is
reported once, at the first node that reads it.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any

from bt_clutter.context import Context
from bt_clutter.loading.parameters import substitute
from bt_clutter.loading.source import inputs, mapping
from bt_clutter.loading.state import IncludeSite, LoadState
from bt_clutter.yamlsrc import Problem, YMap, YNode, did_you_mean


def blackboard_section(state: LoadState, doc: YMap, ctx: Context,
                       params: Mapping[str, Any]) -> None:
    """The root file's initial values and inputs: keys given from outside."""
    section = mapping(state, doc, "blackboard")
    if section is not None:
        for key, node in section.items():
            value = substitute(state, node, params)
            state.blackboard[ctx.key(key)] = value
            state.provided.add(ctx.key(key))
    for input_key in inputs(state, doc):
        state.provided.add(ctx.key(input_key))


def subtree_blackboard(state: LoadState, doc: YMap, sub_ctx: Context,
                       sub_params: Mapping[str, Any], include_node: YNode,
                       sub_name: str) -> None:
    """An included file's initial values (in its scope) and its inputs, which the
    including tree must provide (:func:`check_blackboard`)."""
    section = mapping(state, doc, "blackboard")
    if section is not None:
        for key, node in section.items():
            state.blackboard[sub_ctx.key(key)] = substitute(state, node, sub_params)
            state.provided.add(sub_ctx.key(key))
    # The subtree's inputs come from the including tree: its reads of them are
    # satisfied here, and check_blackboard checks that the includer provides them.
    for input_key in inputs(state, doc):
        site = state.includes[0] if state.includes else None
        state.include_inputs.append((sub_ctx.key(input_key), include_node, sub_name, input_key,
                                     site))


def _basename(key: str) -> str:
    return key.rstrip("/").rsplit("/", 1)[-1]


def _closest(key: str, keys: Iterable[str]) -> str | None:
    """The key of ``keys`` with ``key``'s last name, else the closest by that name."""
    keys = sorted(keys)
    same = [k for k in keys if _basename(k) == _basename(key)]
    if same:
        return same[0]
    by_name = {_basename(k): k for k in keys}
    close = difflib.get_close_matches(_basename(key), list(by_name), n=1, cutoff=0.6)
    return by_name[close[0]] if close else None


def remap_fix(site: IncludeSite, key: str, written: set[str]) -> str | None:
    """The ``remap:`` on ``site`` that makes the unwritten ``key`` written: the
    subtree's own key mapped to a key the including tree writes, or the subtree's
    writer of a same-named key mapped to the key it reads."""
    scope = site.scope
    if key.startswith(scope):
        rel = key[len(scope):]
        if "/" in rel:  # a key of a subtree nested in it: not reachable from this include
            return None
        outside = [k for k in written if not k.startswith(scope)]
        found = _closest(key, outside)
        return f"remap: {{{rel}: {found}}}" if found else None
    inside = [k for k in written if k.startswith(scope) and "/" not in k[len(scope):]]
    found = _closest(key, inside)
    return f"remap: {{{found[len(scope):]}: {key}}}" if found else None


def _written_outside(site: IncludeSite, written: set[str]) -> str:
    keys = sorted(k for k in written if not k.startswith(site.scope))
    return ", ".join(keys[:8]) + (", ..." if len(keys) > 8 else "") if keys else "none"


def _wiring_problem(site: IncludeSite, key: str, what: str, written: set[str]) -> Problem:
    """A problem at the root file's include: ``what`` (inside the subtree) needs
    ``key``, which nothing writes; with the remap that fixes it, when one does."""
    fix = remap_fix(site, key, written)
    head = f"included tree {site.name!r} (scope {site.scope}): {what} but nothing writes it"
    if fix is not None:
        return site.node.problem(f"{head}; fix it on this include with {fix}")
    rel = key[len(site.scope):] if key.startswith(site.scope) else key
    return site.node.problem(
        f"{head}; write {key} in the including tree, remap it on this include to a key "
        f"that is written (remap: {{{rel}: /key}}; written: {_written_outside(site, written)}) "
        "or list it under 'inputs:'")


def check_blackboard(state: LoadState) -> None:
    """Every subtree input and every node's read is written by something. What a
    subtree needs is reported at the root file's include (its wiring is the fix)."""
    written = set(state.provided) | state.rejected_writes
    for info in state.info.values():
        written.update(info.writes)
    reported: set[str] = set()
    for key, include_node, sub_name, input_name, site in state.include_inputs:
        if key in written or key in reported:
            continue
        reported.add(key)
        if site is not None and site.node is not include_node:
            where = f"{include_node.file}:{include_node.line}:{include_node.col}"
            state.problems.append(_wiring_problem(
                site, key, f"its include of {sub_name} ({where}) takes input {input_name!r} "
                f"as {key}", written))
            continue
        fix = remap_fix(site, key, written) if site is not None else None
        state.problems.append(include_node.problem(
            f"{sub_name} takes input {input_name!r} ({key}) but nothing in the including "
            f"tree writes it{did_you_mean(key, written)}; "
            + (f"fix it with {fix}" if fix else
               f"write it, remap it to a key that is written (remap: {{{input_name}: /key}}) "
               "or list it under 'inputs:'")))
    written |= {key for key, *_ in state.include_inputs}
    for id_, info in sorted(state.info.items(), key=lambda i: (i[1].file, i[1].line, i[1].col)):
        for key in info.reads:
            if key in written:
                continue
            site = state.sites.get(id_)
            if site is not None:
                state.problems.append(_wiring_problem(
                    site, key, f"node {info.type!r} at {info.file}:{info.line}:{info.col} "
                    f"reads {key}", written))
            else:
                state.problems.append(Problem(info.file, info.line, info.col,
                    f"node {info.type!r} reads blackboard key {key!r} but nothing writes it"
                    f"{did_you_mean(key, written)}; declare it under 'inputs:' if it comes from outside"))
            written.add(key)  # report each key once
