"""Run a benchmark on one core: BLAS threads must be pinned before numpy loads.

The speed targets are stated "on one core"; numpy's threaded BLAS on a shared
machine makes figures noisy, so a benchmark re-executes itself once with
``OPENBLAS_NUM_THREADS=1`` (and friends) unless they are already set.
"""

from __future__ import annotations

import os
import subprocess
import sys

_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def reexec_single_core(argv: list[str]) -> int | None:
    """Re-run ``bt-clutter <argv>`` single-threaded; None when already single-threaded."""
    if all(os.environ.get(v) == "1" for v in _VARS):
        return None
    env = dict(os.environ, **{v: "1" for v in _VARS})
    return subprocess.call([sys.executable, "-m", "bt_clutter", *argv], env=env)
