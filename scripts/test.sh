#!/usr/bin/env bash
# Quickstart 2: set up, then run the linter, the layer contracts and type checks, the
# tests, and the documentation build (strict: a broken link or a missing page fails).
# --fast: the same checks, but only the tests marked neither sim nor slow, and no docs
# build (a quick loop while editing; CI runs the full script). Other arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
fast=0
args=()
for arg in "$@"; do
    if [[ $arg == --fast ]]; then fast=1; else args+=("$arg"); fi
done
bash scripts/setup.sh
.venv/bin/ruff check .
.venv/bin/python scripts/check_types.py   # lint-imports (layers) + mypy
if (( fast )); then
    exec .venv/bin/python -m pytest -m "not sim and not slow" ${args[@]+"${args[@]}"}
fi
.venv/bin/python -m pytest ${args[@]+"${args[@]}"}
NO_MKDOCS_2_WARNING=1 exec .venv/bin/mkdocs build --strict --quiet
