"""The registered experiments, by name: how ``experiment report`` finds a report.

A results file names its experiment (``"experiment": "sorting"``); the report
that redraws it is the ``report`` of the :class:`~bt_clutter.experiments.engine.Experiment`
registered under that name, never a function the file names. Registered are:

* the project's experiments (:data:`BUILTIN`: name -> module defining ``EXPERIMENT``);
* plugins' experiments: entry points in the group ``bt_clutter.experiments``,
  ``name = "package.module"`` (a module defining ``EXPERIMENT``), installed with
  the plugin -- code the user installed, not code a results file chose;
* experiments registered in this process with :func:`register` (every
  :func:`~bt_clutter.experiments.engine.run_sweep` registers its own, so a
  script or a test can redraw what it just ran).

    >>> "sorting" in names()
    True
"""

from __future__ import annotations

import importlib
from importlib import metadata
from typing import Any

ENTRY_POINTS = "bt_clutter.experiments"
BUILTIN = {
    "sorting": "bt_clutter.experiments.sorting",
    "exploration": "bt_clutter.experiments.exploration",
    "perception": "bt_clutter.experiments.perception",
    "shelf": "bt_clutter.experiments.shelf",
    "contextual": "bt_clutter.experiments.contextual",
    "contextual-shelf": "bt_clutter.experiments.contextual_shelf",
    "find-brick": "bt_clutter.experiments.find_brick",
}
_IN_PROCESS: dict[str, Any] = {}


class UnknownExperiment(LookupError):
    """No experiment is registered under a name (the message lists the known ones)."""


def register(experiment: Any) -> Any:
    """Register ``experiment`` (an ``Experiment``) in this process; returns it."""
    _IN_PROCESS[experiment.name] = experiment
    return experiment


def modules() -> dict[str, str]:
    """Registered experiment name -> the module that defines its ``EXPERIMENT``."""
    found = dict(BUILTIN)
    try:
        points = metadata.entry_points(group=ENTRY_POINTS)
    except Exception:  # broken metadata of some installed package
        points = ()  # type: ignore[assignment]
    for point in points:
        found.setdefault(point.name, point.value.partition(":")[0])
    for name, experiment in _IN_PROCESS.items():
        found[name] = experiment.report.__module__
    return found


def names() -> list[str]:
    return sorted(modules())


def resolve(name: str) -> Any:
    """The ``Experiment`` registered as ``name`` (:class:`UnknownExperiment` if none)."""
    if name in _IN_PROCESS:
        return _IN_PROCESS[name]
    module_name = modules().get(name)
    if module_name is None:
        raise UnknownExperiment(f"no experiment is registered as {name!r}; registered: "
                                f"{', '.join(names())}")
    module = importlib.import_module(module_name)
    experiment = getattr(module, "EXPERIMENT", None)
    if experiment is None or getattr(experiment, "name", None) != name:
        raise UnknownExperiment(f"module {module_name} registers no experiment {name!r}")
    return experiment


def by_module(module_name: str) -> str | None:
    """The registered name whose experiment (or report) lives in ``module_name``."""
    for name, module in modules().items():
        if module == module_name:
            return name
    return None
