#!/usr/bin/env bash
# Regenerate requirements.lock: every package scripts/setup.sh installs, pinned
# with its hashes, for CPython 3.11 on Linux (pip-compile resolves for the
# interpreter it runs on: run it on the platform the lock is for).
# The locked extras: test, ray and docs (what setup.sh and CI need); viewer is
# left out (playwright, for screenshots only). tests/bt_clutter/test_lock.py
# checks the lock still satisfies pyproject.toml.
#
# pip-tools, not uv: pip-compile uses pip's resolver, the one that built the
# environments the published figures came from (uv 0.13 resolved open3d 0.18.0
# where pip picks 0.20.0). Run after changing a dependency in pyproject.toml;
# --upgrade moves every pin to the newest release allowed. Takes a few minutes
# (it downloads the distributions it has no hashes for).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3.11}
TOOL=${LOCK_TOOL_VENV:-build/lock-tool}
if [ ! -x "$TOOL/bin/pip-compile" ]; then
    "$PYTHON" -m venv "$TOOL"
    "$TOOL/bin/python" -m pip install -q 'pip-tools==7.7.0'
fi
# Resolve against PyPI only: no machine-local index or wheel folder in the lock.
env -u PIP_FIND_LINKS -u PIP_EXTRA_INDEX_URL -u PIP_INDEX_URL PIP_CONFIG_FILE=/dev/null \
    "$TOOL/bin/pip-compile" --quiet --extra test --extra ray --extra docs \
    --generate-hashes --allow-unsafe --strip-extras \
    --no-emit-index-url --no-emit-find-links \
    --output-file requirements.lock "$@" pyproject.toml
