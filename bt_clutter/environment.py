"""The software environment a result came from: package versions, Python, CPU.

pybullet episodes are bit-identical on one machine with one set of wheels, but
long ones diverge across environments (a 36-brick sorting episode gave 1.06
and 1.17 manipulations per brick in two environments with the same code), so
every run summary and every results file says where its figures came from::

    >>> desc = describe()
    >>> sorted(desc)
    ['cpu', 'os', 'packages', 'python']
    >>> len(environment_id(desc))
    12

:func:`environment_id` is a short hash of the description: equal ids, equal
environments. :func:`differences` says what differs between descriptions, for
``bt-clutter experiment report`` when rows come from several.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
from collections.abc import Mapping, Sequence
from importlib import metadata
from typing import Any

# The distributions whose versions change figures (and the project itself).
PACKAGES = ("numpy", "scipy", "pybullet", "open3d", "py-trees", "rerun-sdk", "pomdp-py",
            "bt-clutter")
# Environment variables that change which numerical kernels run.
KERNEL_VARIABLES = ("OPENBLAS_CORETYPE",)


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def package_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def describe() -> dict[str, Any]:
    """This process's environment as plain JSON data (cached: it does not change)."""
    return json.loads(json.dumps(_describe()))  # a copy the caller may change


@functools.cache
def _describe() -> dict[str, Any]:
    desc: dict[str, Any] = {
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "os": f"{platform.system()} {platform.machine()}",
        "cpu": cpu_model(),
        "packages": {name: package_version(name) for name in PACKAGES},
    }
    kernels = {v: os.environ[v] for v in KERNEL_VARIABLES if v in os.environ}
    if kernels:
        desc["kernels"] = kernels
    return desc


def environment_id(desc: Mapping[str, Any]) -> str:
    """A short, stable hash of a description."""
    text = json.dumps(desc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


@functools.cache
def current_id() -> str:
    return environment_id(_describe())


def _flat(desc: Mapping[str, Any]) -> dict[str, str]:
    flat: dict[str, str] = {}
    for key, value in desc.items():
        if isinstance(value, Mapping):
            for sub, v in value.items():
                flat[str(sub)] = str(v)
        else:
            flat[key] = str(value)
    return flat


def differences(descs: Sequence[Mapping[str, Any]]) -> list[str]:
    """What differs between environment descriptions: ``["numpy 1.26.4 / 2.0.0", ...]``."""
    flats = [_flat(d) for d in descs]
    keys = sorted({k for f in flats for k in f})
    out = []
    for key in keys:
        values = [f.get(key, "-") for f in flats]
        if len(set(values)) > 1:
            out.append(f"{key} {' / '.join(values)}")
    return out


def summary_line(desc: Mapping[str, Any]) -> str:
    """One line: ``CPython 3.11.2, numpy 1.26.4, ..., CPU Intel(R) ...``."""
    packages = ", ".join(f"{k} {v}" for k, v in desc.get("packages", {}).items() if v)
    return f"{desc.get('python', '?')}, {packages}, {desc.get('os', '?')}, CPU {desc.get('cpu', '?')}"
