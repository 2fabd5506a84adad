#!/usr/bin/env bash
# Set up (if needed), lint, and run the default test suite (slow tests are behind `-m slow`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1
.venv/bin/ruff check csot_bench trirelvla_agent tests benchmarks
.venv/bin/python -m pytest -q "$@"
