#!/usr/bin/env bash
# Set up (if needed), then the main job: the scripted (privileged upper bound) and random (lower bound) agents on
# every fixed episode list of every suite (1,650 episodes each, a few minutes each on 2 cores), then the reference
# agent, TriRelVLA tiny with the weights that ship with the package, on 30 episodes of every list (480, the
# leaderboard row's episodes), each ending with the Table 1-shaped summary. Interrupt it and run it again: finished episodes are kept. Extra arguments go to
# csot-eval (e.g. `--episodes 5` for a quick look).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1
for agent in scripted random; do
  .venv/bin/csot-eval --agent "$agent" --suite all --split all --num-envs 2 --out "runs/$agent" "$@"
done
.venv/bin/csot-eval --agent trirelvla --suite all --split all --episodes 30 --num-envs 2 --out runs/trirelvla "$@"
