"""``bt-clutter init plugin``: the package it writes is the tutorial's, and installs and runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import setuptools

from bt_clutter.programs.cli import main
from bt_clutter.programs.init_plugin import plugin_files

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "nudge_plugin"
BIN = Path(sys.executable).parent


def tree_files(folder: Path) -> dict[Path, str]:
    return {p.relative_to(folder): p.read_text(encoding="utf-8") for p in folder.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts}


def test_the_docs_example_is_what_init_writes_for_its_name() -> None:
    assert plugin_files("nudge_plugin") == tree_files(EXAMPLE)


def test_the_name_replaces_the_example_name_everywhere(tmp_path: Path, capsys) -> None:
    assert main(["init", "plugin", str(tmp_path / "my-prims")]) == 0
    files = tree_files(tmp_path / "my-prims")
    assert set(files) == {Path(p) for p in ("pyproject.toml", "README.md", "my_prims/__init__.py",
                                           "my_prims/nudge.py", "trees/nudge.yaml",
                                           "tests/test_nudge.py")}
    assert not any("nudge_plugin" in text or "nudge-plugin" in text for text in files.values())
    assert 'my_prims = "my_prims.nudge"' in files[Path("pyproject.toml")]
    assert 'name = "my-prims"' in files[Path("pyproject.toml")]
    assert "pip install -e ." in capsys.readouterr().out


def test_a_non_empty_directory_is_refused_and_left_alone(tmp_path: Path, capsys) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["init", "plugin", str(tmp_path), "--name", "fresh_prims"]) == 2
    assert f"{tmp_path} is not empty" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize(("name", "message"), [
    ("My-Prims", "must be a lowercase Python identifier"),
    ("class", "must be a lowercase Python identifier"),
    ("json", "a module named 'json' is already importable"),
])
def test_unusable_names_are_refused(tmp_path: Path, capsys, name: str, message: str) -> None:
    assert main(["init", "plugin", str(tmp_path / "p"), "--name", name]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "p").exists()


@pytest.mark.slow
def test_the_plugin_installs_passes_its_test_and_runs_its_tree(tmp_path: Path) -> None:
    """As a user would: init, pip install (offline, no build isolation), then its own test
    and ``bt-clutter run`` from the plugin's folder; the package comes from the install."""
    version = tuple(int(part) for part in setuptools.__version__.split(".")[:2])
    assert version >= (70, 1), ("an offline wheel build needs setuptools >= 70.1 (the test "
                                f"extra: pip install -e '.[test]'), found {setuptools.__version__}")
    plugin, site = tmp_path / "my-prims", tmp_path / "site"
    assert main(["init", "plugin", str(plugin)]) == 0
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index",
         "--no-build-isolation", "--target", str(site), str(plugin)],
        capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stdout + install.stderr
    assert (site / "my_prims" / "nudge.py").is_file()
    env = dict(os.environ, PYTHONPATH=str(site), OPENBLAS_NUM_THREADS="1")

    tests = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                            str(plugin / "tests")], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=600)
    assert tests.returncode == 0, tests.stdout + tests.stderr
    assert "3 passed" in tests.stdout

    listed = subprocess.run([str(BIN / "bt-clutter"), "nodes", "--kind", "primitive"],
                            env=env, capture_output=True, text=True, timeout=600)
    assert "my_prims.nudge — Push the target" in listed.stdout, listed.stdout + listed.stderr
    assert "(plugin my_prims)" in listed.stdout
    assert "distance: a number = 0.05 [0, ] m  how far to push" in listed.stdout

    run = subprocess.run([str(BIN / "bt-clutter"), "run", "trees/nudge.yaml", "--quiet",
                          "--json", str(tmp_path / "summary.json")], cwd=plugin, env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "success"
    assert summary["bindings"] == {"nudge": "my_prims.nudge"}
    assert summary["primitives"]["nudge"]["executions"] == 2
