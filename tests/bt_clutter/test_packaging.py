"""The wheel: one top-level package with its trees, usable from outside the clone."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_every_package_folder_is_listed_for_the_wheel() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = set()
    for name, folder in config["package-dir"].items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder)
            if "__pycache__" not in rel.parts:
                found.add(".".join((name, *rel.parts)))
    assert found - listed == set(), "add these to [tool.setuptools] packages"
    assert listed - found == set()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(out), str(ROOT)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    (path,) = out.glob("bt_clutter-*.whl")
    return path


@pytest.mark.slow
def test_wheel_holds_only_bt_clutter_and_its_trees(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    dist_info = "-".join(wheel.name.split("-")[:2]) + ".dist-info"
    assert {n.split("/")[0] for n in names} == {"bt_clutter", dist_info}
    for expected in ("bt_clutter/trees/sort.yaml", "bt_clutter/trees/explore.yaml",
                     "bt_clutter/trees/scenes/pathological.yaml",
                     "bt_clutter/trees/grids/search_4x4.yaml", "bt_clutter/sim/tabletop.py",
                     "bt_clutter/perception/tabletop.py", "bt_clutter/primitives/pick_drop.py",
                     "bt_clutter/trees/contexts/default.yaml",
                     "bt_clutter/trees/subtrees/horizon.yaml",
                     "bt_clutter/cooccurrence/lbp.py", "bt_clutter/py.typed",
                     "bt_clutter/programs/plugin_template/pyproject.toml.tmpl",
                     "bt_clutter/programs/plugin_template/PACKAGE/nudge.py.tmpl"):
        assert expected in names
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "[bt_clutter.plugins]" in text and "sim = bt_clutter.sim:PLUGIN" in text


@pytest.mark.slow
def test_installed_wheel_runs_shipped_trees_from_any_directory(wheel: Path,
                                                               tmp_path: Path) -> None:
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(site), str(wheel)], check=True, capture_output=True)
    env = dict(os.environ, PYTHONPATH=str(site))
    work = tmp_path / "elsewhere"
    work.mkdir()
    # The test venv holds an editable install of the clone: its import finder must not
    # fill in what the wheel lacks, so the interpreter drops it first.
    only_wheel = ("import sys; sys.meta_path[:] = [f for f in sys.meta_path "
                  "if 'editable' not in type(f).__module__]; ")

    def cli(*args: str) -> subprocess.CompletedProcess[str]:
        code = only_wheel + "from bt_clutter.programs.cli import main; sys.exit(main())"
        return subprocess.run([sys.executable, "-c", code, *args], cwd=work, env=env,
                              capture_output=True, text=True, timeout=600)

    where = subprocess.run([sys.executable, "-c", only_wheel + (
        "import importlib, pkgutil, bt_clutter\n"
        "mods = [m.name for m in pkgutil.walk_packages(bt_clutter.__path__, 'bt_clutter.')\n"
        "        if not m.name.endswith('__main__')]\n"
        "files = [importlib.import_module(m).__file__ for m in mods]\n"
        "print(len(files), all(f.startswith(sys.argv[1]) for f in files))")
        , str(site)], cwd=work, env=env, capture_output=True, text=True)
    assert where.returncode == 0 and where.stdout.split()[1] == "True", where
    listing = cli("trees")
    assert listing.returncode == 0 and "sort " in listing.stdout
    assert cli("validate", "sort", "naive_sort", "explore").returncode == 0
    run = cli("run", "explore", "--quiet", "--json", "explore.json")
    assert run.returncode == 0, run.stderr
    assert json.loads((work / "explore.json").read_text())["status"] == "success"
    sort = cli("run", "sort", "--quiet", "--max-ticks", "30", "--json", "sort.json")
    assert json.loads((work / "sort.json").read_text())["status"] == "max_ticks", sort.stderr
    exp = cli("experiment", "exploration", "--figure", "3.5", "--placements", "1",
              "--no-progress", "--out", "exp")
    assert exp.returncode == 0, exp.stderr
    assert (work / "exp" / "fig3_5.png").is_file()
