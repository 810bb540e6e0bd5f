"""The core, the grid world and its planner work with pybullet and open3d absent."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

# Runs in a fresh interpreter where importing pybullet or open3d fails, as on a
# machine without them.
SCRIPT = textwrap.dedent("""
    import importlib.abc, sys

    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("pybullet", "pybullet_data", "open3d"):
                raise ImportError(f"{name} is blocked for this test")
            return None

    sys.meta_path.insert(0, Block())

    import bt_clutter.loader, bt_clutter.runner, bt_clutter.contracts, bt_clutter.registry
    from bt_clutter.loader import load_tree
    from bt_clutter.runner import run_tree
    from bt_clutter.planners.exploration import best_plan
    from bt_clutter.beliefs.grid import Knowledge

    assert load_tree("explore").node_count > 10
    summary = run_tree("explore", seed=3)
    assert summary["status"] == "success", summary
    assert best_plan(Knowledge.parse("? ?\\no ."), 1).gain == 1
    blocked = [m for m in sys.modules if m.split(".")[0] in ("pybullet", "open3d")]
    assert not blocked, blocked
    print("ok", summary["metrics"]["actions"])
""")


@pytest.mark.slow
def test_grid_exploration_runs_with_pybullet_and_open3d_blocked() -> None:
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.startswith("ok ")


@pytest.mark.slow
def test_validating_a_grid_tree_imports_no_simulator() -> None:
    code = ("import sys; from bt_clutter.programs.cli import main; rc = main(['validate', "
            "'explore']); heavy = [m for m in sys.modules if m.split('.')[0] in "
            "('pybullet', 'open3d', 'scipy', 'matplotlib')]; print(rc, heavy)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.stdout.strip().endswith("0 []"), proc.stdout + proc.stderr
