"""requirements.lock agrees with pyproject.toml: every dependency the project
declares, in the extras scripts/setup.sh installs, is pinned in the lock at a
version its specifier allows, with hashes. Offline: it parses the two files. A
dependency added to pyproject without `scripts/lock.sh` fails here, not in a
fresh clone's `pip install --require-hashes`."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[2]
LOCK = ROOT / "requirements.lock"
# Extras not locked, with why: setup.sh does not install them.
UNLOCKED_EXTRAS = {"viewer": "playwright, for screenshots of the web viewer only"}
# What the lock is resolved for (scripts/lock.sh: CPython 3.11 on Linux).
MARKERS = {"python_version": "3.11", "python_full_version": "3.11.0", "sys_platform": "linux",
           "platform_system": "Linux", "os_name": "posix", "implementation_name": "cpython",
           "platform_python_implementation": "CPython"}


def _project() -> dict:
    with open(ROOT / "pyproject.toml", "rb") as fh:
        return tomllib.load(fh)["project"]


def _lock() -> tuple[str, dict[str, Version], dict[str, int]]:
    """The lock's header, its pins (canonical name -> version) and hashes per pin."""
    text = LOCK.read_text(encoding="utf-8")
    header = "".join(line for line in text.splitlines(keepends=True) if line.startswith("#"))
    pins: dict[str, Version] = {}
    hashes: dict[str, int] = {}
    current = None
    for line in text.splitlines():
        if m := re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+?)\s*\\?$", line):
            current = canonicalize_name(m[1])
            assert current not in pins, f"{current} is pinned twice"
            pins[current], hashes[current] = Version(m[2]), 0
        elif line.strip().startswith("--hash=sha256:") and current:
            hashes[current] += 1
        elif line and not line.startswith((" ", "#")):
            raise AssertionError(f"requirements.lock: not a pin: {line!r}")
    return header, pins, hashes


def _locked_extras(header: str) -> set[str]:
    return set(re.findall(r"--extra[= ](\w+)", header))


def test_the_lock_covers_exactly_the_extras_setup_installs() -> None:
    header, _, _ = _lock()
    declared = set(_project()["optional-dependencies"])
    assert _locked_extras(header) == declared - set(UNLOCKED_EXTRAS), (
        "a new extra: lock it (scripts/lock.sh) or list it in UNLOCKED_EXTRAS")
    assert "Python 3.11" in header


def _declared() -> list[tuple[str, Requirement]]:
    header, _, _ = _lock()
    project = _project()
    reqs = [("dependencies", Requirement(r)) for r in project["dependencies"]]
    for extra in sorted(_locked_extras(header)):
        reqs += [(f"[{extra}]", Requirement(r)) for r in project["optional-dependencies"][extra]]
    return [(where, r) for where, r in reqs if r.marker is None or r.marker.evaluate(MARKERS)]


@pytest.mark.parametrize(("where", "req"), _declared(), ids=lambda v: str(v))
def test_every_declared_dependency_is_pinned_within_its_specifier(where: str,
                                                                  req: Requirement) -> None:
    _, pins, hashes = _lock()
    name = canonicalize_name(req.name)
    assert name in pins, f"{req} ({where}) is not in requirements.lock: run scripts/lock.sh"
    assert req.specifier.contains(pins[name], prereleases=True), (
        f"requirements.lock pins {name}=={pins[name]}, but {where} asks {req}: run scripts/lock.sh")
    assert hashes[name] > 0


def test_every_pin_has_a_hash_and_setup_installs_the_lock() -> None:
    _, pins, hashes = _lock()
    assert len(pins) > 50  # the whole closure, not just the direct dependencies
    assert [n for n, count in hashes.items() if count == 0] == []
    setup = (ROOT / "scripts" / "setup.sh").read_text(encoding="utf-8")
    assert "--require-hashes -r requirements.lock" in setup
    assert "--no-deps" in setup
