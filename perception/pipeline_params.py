"""A pipeline's parameters, filled once from its one declaration.

A pipeline module declares its tunables once (``PARAMS``, :class:`~bt_clutter.params.Param`
by name). The loader fills a tree's ``observe`` node from that declaration; a
direct caller (a test, a benchmark, an experiment without a tree) fills them here,
so the pipeline itself never merges defaults, it only checks that it got them all::

    prm = filled(PARAMS, {"region_gap": 0.01}, "tabletop perception")
    run_pipeline(frame, prm, rng=rng)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bt_clutter.params import Param
from bt_clutter.yamlsrc import did_you_mean


def filled(specs: Mapping[str, Param], overrides: Mapping[str, Any] | None,
           owner: str) -> dict[str, Any]:
    """Every parameter of ``specs``: its default, or the checked value of ``overrides``.
    Raises ``TypeError`` on an unknown name or a value of the wrong type."""
    given = dict(overrides or {})
    unknown = sorted(set(given) - set(specs))
    if unknown:
        hint = did_you_mean(unknown[0], specs)
        raise TypeError(f"unknown {owner} parameter(s): {unknown}{hint}")
    for name, value in given.items():
        error = specs[name].check(value)
        if error:
            raise TypeError(f"{owner} parameter {name!r}: {error}")
    return {name: given.get(name, spec.default) for name, spec in specs.items()}


def check_filled(specs: Mapping[str, Param], params: Mapping[str, Any], owner: str) -> None:
    """Raise ``TypeError`` unless ``params`` names exactly the parameters of ``specs``
    (as the loader fills them): a pipeline is given its parameters, it does not guess."""
    missing = sorted(set(specs) - set(params))
    unknown = sorted(set(params) - set(specs))
    if unknown:
        hint = did_you_mean(unknown[0], specs)
        raise TypeError(f"unknown {owner} parameter(s): {unknown}{hint}")
    if missing:
        raise TypeError(f"{owner} needs every parameter filled; missing: {missing} (fill "
                        f"them with perception.pipeline_params.filled, as the loader does)")
