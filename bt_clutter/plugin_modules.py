"""Import a package's registering submodules, tolerating ones not written yet.

Only a module that is itself missing is skipped; any error inside an existing
module propagates, so :func:`bt_clutter.registry.load_plugins` reports it.
"""

from __future__ import annotations

import importlib


def import_submodules(package: str, names: tuple[str, ...]) -> None:
    for name in names:
        full = f"{package}.{name}"
        try:
            importlib.import_module(full)
        except ModuleNotFoundError as exc:
            if exc.name != full:
                raise
