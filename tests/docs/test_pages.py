"""The documentation's examples run as written: the page is the test's input.

Fenced blocks with a ``title="NAME"`` are files, written to a scratch folder;
untitled ``python`` blocks run there in order, in one namespace; ``sh`` blocks'
``bt-clutter ...`` lines run through the CLI's ``main`` in the same process;
then every ``test_*`` function the Python blocks defined is called (with a
fresh folder when it takes ``tmp_path``).
"""


from __future__ import annotations

import contextlib
import inspect
import io
import itertools
import os
import re
import shlex
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import py_trees
import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```\s*$", re.M | re.S)
TITLE = re.compile(r'title="([^"]+)"')


@dataclass(frozen=True)
class Block:
    language: str
    title: str | None
    text: str
    line: int


def blocks(page: str) -> list[Block]:
    text = (DOCS / page).read_text(encoding="utf-8")
    found = []
    for match in FENCE.finditer(text):
        title = TITLE.search(match.group(2))
        found.append(Block(match.group(1), title.group(1) if title else None, match.group(3),
                           text.count("\n", 0, match.start()) + 1))
    return found


@contextlib.contextmanager
def inside(folder: Path) -> Iterator[None]:
    before = os.getcwd()
    os.chdir(folder)
    sys.path.insert(0, str(folder))
    try:
        yield
    finally:
        sys.path.remove(str(folder))
        os.chdir(before)


@contextlib.contextmanager
def without(folder: Path) -> Iterator[None]:
    """The folder off ``sys.path`` and its modules forgotten, as for a real ``bt-clutter``
    started there (the script's ``sys.path`` holds its own folder, not the current one)."""
    sys.path.remove(str(folder))
    local = {name: m for name, m in sys.modules.items()
             if str(getattr(m, "__file__", None) or "").startswith(str(folder))}
    for name in local:
        del sys.modules[name]
    try:
        yield
    finally:
        sys.path.insert(0, str(folder))
        sys.modules.update(local)


def run_command(command: str, folder: Path, where: str) -> None:
    """One ``[PYTHONPATH=.] bt-clutter ...`` line, in this process; it must exit 0, or
    non-zero when the line goes on with ``|| ...`` (a command shown failing)."""
    from bt_clutter.programs.cli import main

    command, fails, _ = command.partition(" || ")
    words = shlex.split(command)
    local = words[:1] == ["PYTHONPATH=."]
    words = words[1:] if local else words
    if words[:1] != ["bt-clutter"]:
        return
    with contextlib.ExitStack() as stack:
        if not local:
            stack.enter_context(without(folder))
        stack.enter_context(contextlib.redirect_stdout(io.StringIO()))
        err = stack.enter_context(contextlib.redirect_stderr(io.StringIO()))
        code = main(words[1:])
    assert (code != 0) == bool(fails), f"{where}: {command!r} exited {code}: {err.getvalue()}"


def run_page(page: str, folder: Path, fresh: Iterator[Path]) -> dict[str, object]:
    """Run ``page``'s examples in ``folder``; returns the namespace."""
    found = blocks(page)
    for block in found:
        if block.title:
            (folder / block.title).parent.mkdir(parents=True, exist_ok=True)
            (folder / block.title).write_text(block.text, encoding="utf-8")
    namespace: dict[str, object] = {"__name__": f"docs_{Path(page).stem.replace('-', '_')}"}
    with inside(folder):
        for block in found:
            where = f"{page}:{block.line}"
            if block.title:
                continue
            py_trees.blackboard.Blackboard.clear()
            if block.language == "python":
                exec(compile("\n" * block.line + block.text, page, "exec"), namespace)  # noqa: S102
            elif block.language == "sh":
                for line in block.text.splitlines():
                    run_command(line.split("#", 1)[0].strip(), folder, where)
        for name, fn in list(namespace.items()):
            if name.startswith("test_") and callable(fn):
                py_trees.blackboard.Blackboard.clear()
                takes = inspect.signature(fn).parameters
                fn(**({"tmp_path": next(fresh)} if "tmp_path" in takes else {}))
    return namespace


@pytest.mark.parametrize("page", ["testing.md", "primitives.md"])
def test_every_example_of_the_page_runs(page, tmp_path_factory):
    fresh = (tmp_path_factory.mktemp("example") for _ in itertools.count())
    namespace = run_page(page, tmp_path_factory.mktemp("page"), fresh)
    assert any(block.language == "python" for block in blocks(page)), namespace
