"""Where a sweep's rows came from: the command, the commit, the machine, the date.

A results file's header carries one record per invocation that wrote rows into
it (a sweep, then each ``--resume``), so a results page generated from the file
alone (``bt-clutter experiment report DIR --markdown PAGE``) can say what ran,
on which code and on how loaded a machine, without anyone copying it by hand::

    {"command": "bt-clutter experiment shelf --scenes 5", "commit": "f9f08a6...",
     "dirty": false, "version": "0.1.0", "python": "3.11.7", "platform": "Linux-...-x86_64",
     "cores": 2, "load_start": [1.2, 1.5, 1.6], "load_end": [2.0, 1.8, 1.7],
     "started": "2026-12-23T20:30:00Z", "finished": "2026-12-23T20:35:12Z",
     "packages": {"numpy": "2.2.1", "pybullet": "3.2.7", ...}}

Every field may be missing (files written before these records existed have
none; a package installed without its git checkout has no commit).
"""

from __future__ import annotations

import datetime
import os
import platform
import shlex
import subprocess
import sys
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

# Distributions whose versions change episodes (DESIGN: quote figures with their environment).
PACKAGES = ("numpy", "scipy", "pybullet", "open3d", "py-trees", "rerun-sdk")


def now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def load_average() -> list[float] | None:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # not available on this platform
        return None


def git_commit(where: Path | None = None) -> tuple[str | None, bool | None]:
    """The checkout's HEAD commit and whether its tracked files differ from it
    (``(None, None)`` outside a git checkout)."""
    folder = where or Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(folder), "rev-parse", "HEAD"],
                              capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None, None
        status = subprocess.run(["git", "-C", str(folder), "status", "--porcelain",
                                 "--untracked-files=no"], capture_output=True, text=True,
                                timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None, None
    return head.stdout.strip(), bool(status.stdout.strip()) if status.returncode == 0 else None


def command_line(argv: Sequence[str] | None = None) -> str:
    """The command as typed: the program's name (not its path) and its arguments."""
    args = list(sys.argv if argv is None else argv)
    if not args:
        return ""
    return shlex.join([Path(args[0]).name, *args[1:]])


def collect(command: str | None = None) -> dict[str, Any]:
    """The record of this invocation, at its start (:func:`finish` completes it)."""
    commit, dirty = git_commit()
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    try:
        version = metadata.version("bt-clutter")
    except metadata.PackageNotFoundError:
        version = None
    return {"command": command if command is not None else command_line(),
            "commit": commit, "dirty": dirty, "version": version,
            "python": platform.python_version(), "platform": platform.platform(),
            "cores": os.cpu_count(), "load_start": load_average(), "started": now(),
            "packages": versions}


def finish(record: Mapping[str, Any], jobs_run: int) -> dict[str, Any]:
    """``record`` with its end: the time, the load average, how many jobs it ran."""
    return {**record, "finished": now(), "load_end": load_average(), "jobs_run": jobs_run}
