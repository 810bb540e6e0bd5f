"""The pytest fixture ``bt_tree``, installed with the package (a ``pytest11`` entry
point: every pytest run in an environment with bt-clutter has it).

    def test_retries(bt_tree):
        result = bt_tree('''
            tree: t
            world: clock
            primitives: {grasp: testing.scripted}
            root:
              retry:
                attempts: 3
                child: {primitive: {slot: grasp, outcomes: [failure, failure, success]}}
        ''')
        assert result.status == "success"

``bt_tree(text, **options)`` writes the text (dedented) to ``tree.yaml`` in the test's
``tmp_path`` and runs it with :func:`bt_clutter.testing.run`; ``bt_tree.write(text,
name)`` writes another file beside it (a subtree to include, a module of test
doubles: the folder is on ``sys.path`` for the test). Nothing is imported from
bt-clutter until a test uses the fixture.
"""

from __future__ import annotations

import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from bt_clutter.testing import TreeResult


class TreeFolder:
    """The test's folder of tree files, and the runner of its trees (``bt_tree``)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def write(self, text: str, name: str = "tree.yaml") -> Path:
        """Write ``text`` (dedented) to ``name`` in the folder; its path."""
        path = self.folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
        return path

    def __call__(self, text: str | None = None, name: str = "tree.yaml",
                 **options: Any) -> TreeResult:
        """Write ``text`` to ``name`` (None: run the file ``name`` already written) and
        run it; ``options`` go to :func:`bt_clutter.testing.run`."""
        from bt_clutter.testing import run

        path = self.folder / name if text is None else self.write(text, name)
        return run(path, **options)


@pytest.fixture
def bt_tree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[TreeFolder]:
    """Write a tree (YAML text) into ``tmp_path`` and run it: ``bt_tree(text, **options)``
    returns a :class:`bt_clutter.testing.TreeResult`."""
    monkeypatch.syspath_prepend(str(tmp_path))
    yield TreeFolder(tmp_path)
    for module in [name for name, m in sys.modules.items()
                   if str(getattr(m, "__file__", None) or "").startswith(str(tmp_path))]:
        del sys.modules[module]  # a double of the same name in the next test is its own
