"""Blackboard wiring: a file's initial ``blackboard:`` values and ``inputs:``, and the
check that every key a node reads is written by something.

    blackboard: {horizon: 1}     # initial values (the runner writes them first)
    inputs: [belief]             # keys that come from outside the tree

Keys are absolute once a node's context resolved them (subtree scopes, remaps).
A subtree's ``inputs:`` are the including tree's to provide. Each unwritten key is
reported once, at the first node that reads it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bt_clutter.context import Context
from bt_clutter.loading.parameters import substitute
from bt_clutter.loading.source import inputs, mapping
from bt_clutter.loading.state import LoadState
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
        state.include_inputs.append((sub_ctx.key(input_key), include_node, sub_name, input_key))


def check_blackboard(state: LoadState) -> None:
    """Every subtree input and every node's read is written by something."""
    written = set(state.provided) | state.rejected_writes
    for info in state.info.values():
        written.update(info.writes)
    reported: set[str] = set()
    for key, include_node, sub_name, input_name in state.include_inputs:
        if key in written or key in reported:
            continue
        reported.add(key)
        state.problems.append(include_node.problem(
            f"{sub_name} takes input {input_name!r} ({key}) but nothing in the including "
            f"tree writes it{did_you_mean(key, written)}; write it, remap it to a key that "
            f"is written (remap: {{{input_name}: /key}}) or list it under 'inputs:'"))
    written |= {key for key, *_ in state.include_inputs}
    for info in sorted(state.info.values(), key=lambda i: (i.file, i.line, i.col)):
        for key in info.reads:
            if key not in written:
                state.problems.append(Problem(info.file, info.line, info.col,
                    f"node {info.type!r} reads blackboard key {key!r} but nothing writes it"
                    f"{did_you_mean(key, written)}; declare it under 'inputs:' if it comes from outside"))
                written.add(key)  # report each key once
