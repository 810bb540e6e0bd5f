"""MkDocs hook: stage the installed package layout for mkdocstrings' API pages.

``sim/``, ``perception/``, ``primitives/`` and ``trees/`` install as
``bt_clutter.*`` through setuptools' package-dir mapping, which griffe (the
loader behind mkdocstrings) cannot follow in a source tree. Before the build
this hook copies that layout (the Python files only) into ``build/docs-stage``,
which ``mkdocs.yml`` gives mkdocstrings as its path. (Copies, not the symlinks of
``scripts/check_types.py``: griffe resolves a symlinked ``__init__.py`` and then
walks the real folder, where the mapped subpackages are not.)
"""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path
from typing import Any

from mkdocs.plugins import event_priority

ROOT = Path(__file__).resolve().parents[1]
STAGE = ROOT / "build" / "docs-stage"


# First among the plugins: mkdocstrings' python handler resolves its ``paths`` (a glob)
# when it starts, and a stage that does not exist yet (a fresh clone) is silently
# replaced by the project folder, whose ``bt_clutter/`` has no ``sim`` subpackage.
@event_priority(100)
def on_config(config: Any, **_: Any) -> Any:
    mapping = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-dir"]
    shutil.rmtree(STAGE, ignore_errors=True)
    skip = shutil.ignore_patterns("__pycache__", "*.yaml")
    for name, folder in sorted(mapping.items()):  # "bt_clutter" first, then its subpackages
        shutil.copytree(ROOT / folder, STAGE / name.replace(".", "/"), ignore=skip,
                        dirs_exist_ok=True)
    return config
