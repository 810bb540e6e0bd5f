#!/usr/bin/env bash
# Quickstart 2: set up, then run the linter, the layer contracts and type checks, and the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check .
.venv/bin/python scripts/check_types.py   # lint-imports (layers) + mypy
exec .venv/bin/python -m pytest "$@"
