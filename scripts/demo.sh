#!/usr/bin/env bash
# Quickstart 1: set up, then run the main job — the sorting demo on the
# built-in default scene — recording a rerun timeline to out/sort.rrd.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/bt-clutter run trees/sort.yaml --record out/sort.rrd --json out/sort.json "$@"
