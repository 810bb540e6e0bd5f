"""Blackboard values as plain, readable data: what the recording shows of each key.

    >>> structured({"h": 2, "pose": np.array([0.51234567, -0.1, 0.02])})
    {'h': 2, 'pose': [0.5123, -0.1, 0.02]}

Dataclasses become mappings of their fields (a perceived brick shows its
centroid, yaw, colour and size; a region its box, state and brick ids), small
arrays become lists, large arrays a shape. :func:`fingerprint` captures the
whole value (large arrays by a digest of their bytes), so a list or array
changed in place is noticed as a change, which object identity would miss.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

SMALL_ARRAY = 16  # elements shown in full
MAX_ITEMS = 30  # list entries shown
MAX_DEPTH = 4
DECIMALS = 4  # 0.1 mm in metres


def structured(value: Any, digest: bool = False, depth: int = 0) -> Any:
    """``value`` as JSON-able data (see the module docstring)."""
    if isinstance(value, enum.Enum):
        return structured(value.value, digest, depth)
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, str):
        return str(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return round(float(value), DECIMALS)
    if isinstance(value, np.ndarray):
        if value.size <= SMALL_ARRAY:
            return structured(value.tolist(), digest, depth)
        summary: dict[str, Any] = {"array": list(value.shape), "dtype": str(value.dtype)}
        if digest:
            summary["digest"] = hashlib.blake2b(np.ascontiguousarray(value).tobytes(),
                                                digest_size=8).hexdigest()
        return summary
    if depth >= MAX_DEPTH:
        return _short(value)
    if isinstance(value, list | tuple | set | frozenset):
        items = list(value)
        shown = items if digest else items[:MAX_ITEMS]
        out = [structured(v, digest, depth + 1) for v in shown]
        if len(items) > len(shown):
            out.append(f"... {len(items) - len(shown)} more")
        return out
    if isinstance(value, Mapping):
        return {str(k): structured(v, digest, depth + 1) for k, v in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: structured(getattr(value, f.name), digest, depth + 1)
                  for f in dataclasses.fields(value) if not f.name.startswith("_")}
        return {"type": type(value).__name__, **fields}
    return _short(value)


def _short(value: Any) -> str:
    summary = getattr(value, "summary", None)
    text = str(summary()) if callable(summary) else repr(value)
    return text if len(text) <= 200 else text[:197] + "..."


def fingerprint(value: Any) -> str:
    """A string that changes whenever ``value`` does (compared by value, not identity)."""
    return json.dumps(structured(value, digest=True), sort_keys=True, default=str)


def as_text(value: Any) -> str:
    """The structured value as short YAML (flow style for lists of numbers)."""
    data = structured(value)
    if not isinstance(data, dict | list):
        return json.dumps(data)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100,
                          allow_unicode=True).rstrip()
