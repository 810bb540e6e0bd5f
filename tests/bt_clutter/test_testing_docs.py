"""docs/testing.md's test files run as a user runs them: written to a fresh folder (no
conftest, no project settings), then the page's ``pytest`` command lines, each in a
pytest of its own that finds the ``bt_tree`` fixture through the installed plugin.
(The page's other examples run in tests/docs/test_pages.py.)"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

PAGE = Path(__file__).resolve().parents[2] / "docs" / "testing.md"
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```\s*$", re.M | re.S)
TITLE = re.compile(r'title="([^"]+)"')


def page_blocks() -> list[tuple[str, str | None, str]]:
    found = []
    for match in FENCE.finditer(PAGE.read_text(encoding="utf-8")):
        title = TITLE.search(match.group(2))
        found.append((match.group(1), title.group(1) if title else None, match.group(3)))
    return found


def pytest_lines() -> list[list[str]]:
    return [shlex.split(line) for language, title, text in page_blocks()
            if language == "sh" and title is None
            for line in text.splitlines() if line.startswith("pytest ")]


def test_the_page_shows_a_test_file_and_the_command_that_runs_it():
    titles = [title for _, title, _ in page_blocks() if title]
    assert any(t.startswith("test_") and t.endswith(".py") for t in titles), titles
    assert pytest_lines()


def test_the_page_test_files_pass_under_pytest_from_a_fresh_folder(tmp_path):
    for _, title, text in page_blocks():
        if title:
            (tmp_path / title).write_text(text, encoding="utf-8")
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    env.pop("PYTEST_ADDOPTS", None)
    for words in pytest_lines():
        done = subprocess.run([sys.executable, "-m", *words, "-p", "no:cacheprovider"],
                              cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, done.stdout + done.stderr
        counts = dict((kind, int(n)) for n, kind in
                      re.findall(r"(\d+) (passed|failed|error|skipped)", done.stdout))
        assert counts.get("passed", 0) >= 6 and set(counts) == {"passed"}, done.stdout


def test_the_plugin_is_installed_and_imports_nothing_heavy():
    from importlib.metadata import entry_points

    assert [e.value for e in entry_points(group="pytest11") if e.name == "bt_clutter"] == [
        "bt_clutter.pytest_plugin"]
    done = subprocess.run(
        [sys.executable, "-c", "import sys, bt_clutter.pytest_plugin; "
         "print(sorted(m for m in sys.modules if m.startswith('bt_clutter')))"],
        capture_output=True, text=True, check=True, timeout=120)
    assert done.stdout.strip() == "['bt_clutter', 'bt_clutter.pytest_plugin']"
