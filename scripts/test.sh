#!/usr/bin/env bash
# Quickstart 2: set up, then run the linter, the layer contracts and type checks, the
# tests, and the documentation build (strict: a broken link or a missing page fails).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check .
.venv/bin/python scripts/check_types.py   # lint-imports (layers) + mypy
.venv/bin/python -m pytest "$@"
NO_MKDOCS_2_WARNING=1 exec .venv/bin/mkdocs build --strict --quiet
