#!/usr/bin/env bash
# Set up bt-clutter on a fresh Debian/Ubuntu machine: the one system library
# open3d's wheel needs, a virtual environment in .venv, the exact packages of
# requirements.lock (the dependencies with the test, ray and docs extras, pinned
# with hashes: two setups get the same wheels, so the same figures; the tests run
# a sweep on a local Ray; scripts/test.sh builds the documentation), then the
# package itself, editable, without dependencies. scripts/lock.sh regenerates
# the lock. Idempotent: a second run only checks; it re-installs when
# requirements.lock or pyproject.toml is newer than the last install.
set -euo pipefail
cd "$(dirname "$0")/.."

# grep without -q reads all of ldconfig's output: -q would stop at the first match,
# ldconfig would die of SIGPIPE, and pipefail would call the library missing.
if ! ldconfig -p 2>/dev/null | grep 'libusb-1.0.so.0' >/dev/null; then
    echo "setup: installing libusb-1.0-0 (needed by open3d)" >&2
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libusb-1.0-0 >/dev/null
fi

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    echo "setup: creating .venv" >&2
    "$PYTHON" -m venv .venv
fi
if ! .venv/bin/python -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    echo "setup: warning: requirements.lock is for Python 3.11, .venv has $(.venv/bin/python -V)" >&2
fi
if ! .venv/bin/python -c "import bt_clutter, py_trees, pybullet, open3d, rerun, rich, pytest, hypothesis, importlinter, mypy, build, ray, mkdocs, material, mkdocstrings, mkdocstrings_handlers.python, mkdocs_include_markdown_plugin" 2>/dev/null \
   || [ pyproject.toml -nt .venv/.installed ] || [ requirements.lock -nt .venv/.installed ]; then
    echo "setup: installing bt-clutter and its dependencies into .venv" >&2
    if ! { .venv/bin/python -m pip install -q --upgrade pip &&
           .venv/bin/python -m pip install -q --require-hashes -r requirements.lock &&
           .venv/bin/python -m pip install -q --no-deps --no-build-isolation -e .; } >.venv/pip.log 2>&1; then
        cat .venv/pip.log >&2
        echo "setup: pip install failed (log above, also in .venv/pip.log)" >&2
        exit 1
    fi
    touch .venv/.installed
fi
