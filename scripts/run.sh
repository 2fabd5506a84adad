#!/usr/bin/env bash
# Set up (if needed), then the main job: the scripted and random reference agents on the fixed episode lists
# of every suite (a few episodes per list), with the summary table printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1
.venv/bin/python -m csot_bench.experts.evaluate --suites scene object task compound --levels 2 --seeds 3 "$@"
