#!/usr/bin/env python3
"""Layer contracts (import-linter) and types (mypy) of the installed package layout.

``sim/``, ``perception/``, ``primitives/`` and ``trees/`` install as
``bt_clutter.*`` through setuptools' package-dir mapping, which neither
import-linter nor mypy can follow in a source tree. This script stages that
layout with symlinks in a temporary directory, runs both tools there, and
prints their findings with the repository's own paths.

    python scripts/check_types.py          # both; exit status non-zero on a finding

mypy also checks the plugin of ``docs/primitives.md`` (``docs/examples/nudge_plugin``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The documentation's plugin package (docs/primitives.md), checked against the staged
# bt_clutter as a user's package would be.
PLUGIN = ROOT / "docs" / "examples" / "nudge_plugin"
EXAMPLES = (PLUGIN / "nudge_plugin", PLUGIN / "tests" / "test_nudge.py",
            ROOT / "docs" / "examples" / "arm_push.py")


def stage(into: Path) -> dict[str, str]:
    """Symlink the package as installed under ``into``; staged -> real path prefixes."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    mapping: dict[str, str] = config["package-dir"]
    package = into / "bt_clutter"
    package.mkdir()
    for entry in (ROOT / "bt_clutter").iterdir():
        (package / entry.name).symlink_to(entry)
    prefixes = {}
    for name, folder in mapping.items():
        if name == "bt_clutter":
            continue
        sub = name.split(".", 1)[1]
        (package / sub).symlink_to(ROOT / folder)
        prefixes[f"bt_clutter/{sub}/"] = f"{folder}/"
    return prefixes


def run(command: list[str], cwd: Path, prefixes: dict[str, str]) -> int:
    env = dict(os.environ, PYTHONPATH=str(cwd))
    proc = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    output = (proc.stdout + proc.stderr).strip()
    for line in output.splitlines():
        for staged, real in prefixes.items():
            line = line.replace(staged, real)
        # flushed: a run stopped from outside (a time or memory limit on the whole script)
        # still shows how far it got (the stop hook twice saw only the contracts' line)
        print(line, flush=True)
    if proc.returncode and not output:
        # A tool killed by a signal (out of memory, a time limit) prints nothing: say so,
        # or the failure reads as the previous tool's last, successful line.
        how = (f"was killed by signal {-proc.returncode}" if proc.returncode < 0
               else f"exited with status {proc.returncode}")
        print(f"{Path(command[0]).name} {' '.join(command[1:3])} {how} and printed nothing")
    return proc.returncode


def main() -> int:
    bin_dir = Path(sys.executable).parent
    with tempfile.TemporaryDirectory(prefix="bt-clutter-stage-") as tmp:
        here = Path(tmp)
        prefixes = stage(here)
        lint = run([str(bin_dir / "lint-imports"), "--no-cache", str(ROOT / "pyproject.toml")],
                   here, prefixes)
        cache = mypy_cache()
        mypy = [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
                "--cache-dir", str(cache)]
        print(f"mypy: bt_clutter{'' if cache.is_dir() else ' (no cache yet: about 30-45 s)'}", flush=True)
        types = run([*mypy, "-p", "bt_clutter"], here, prefixes)
        examples = run([*mypy, *map(str, EXAMPLES)], here, prefixes)
    failed = [name for name, rc in (("contracts", lint), ("types", types),
                                    ("the plugin example's types", examples)) if rc]
    # One verdict last: an excerpt of the output then still says what failed.
    print(f"check_types: {'failed: ' + ', '.join(failed) if failed else 'contracts and types ok'}",
          flush=True)
    return 1 if failed else 0


def mypy_cache() -> Path:
    """mypy's cache: shared by every checkout on this machine (``$BT_CLUTTER_CACHE``,
    default ``~/.cache/bt-clutter``, as the reach table's; mypy keys it by module and
    source hash), so a fresh clone's first check is not a cold 30-45 s; in the checkout
    when ``BT_CLUTTER_CACHE`` is empty."""
    root = os.environ.get("BT_CLUTTER_CACHE", str(Path.home() / ".cache" / "bt-clutter"))
    return Path(root) / "mypy" if root else ROOT / "build" / "mypy-cache"


if __name__ == "__main__":
    sys.exit(main())
