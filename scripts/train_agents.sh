#!/usr/bin/env bash
# Regenerate the demonstrations and train learned agents with the from-scratch recipe at one sample budget.
#
#   bash scripts/train_agents.sh data                      # 700 expert demos with depth (4 x 25 per task) + 35
#                                                          # held-out ones, 10-20 min
#   bash scripts/train_agents.sh train AGENT SEED [STEPS]  # csot-train --recipe scratch, batch 32, resumable
#   bash scripts/train_agents.sh export AGENT SEED [DIR]   # fp16 weights (default: trirelvla_agent/weights/AGENT/),
#                                                          # re-planning after 4 actions of each chunk
#   bash scripts/train_agents.sh row AGENT [DIR]           # leaderboard row: 30 episodes of every list, WORKERS=2
#   bash scripts/train_agents.sh bars AGENT [DIR]          # every episode of the four train lists
#
# Without DIR, `row` and `bars` evaluate the weights that ship with the package (seed 0 of each trained agent);
# with DIR (e.g. leaderboards/weights/trirelvla-s1), those weights.
#
# Every learned image agent trains on the same files for the same number of steps at batch 32 (the sample
# budget); each uses its own scratch learning rate. Run `train` again after an interruption: it resumes from
# the latest checkpoint (saved every 1,000 steps). One torch thread per run: two runs side by side use the two
# cores better than one run with two threads.
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1 OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
DATA=${DATA:-data/v2}
STEPS_DEFAULT=8000
WORKERS=${WORKERS:-2}  # evaluation worker processes of `row` and `bars` (1 beside a training run)

case "${1:-}" in
  data)
    for seed in 0 1 2 3; do
      .venv/bin/csot-generate --suite scene --split train --episodes-per-task 25 --depth --workers 2 \
        --seed "$seed" --no-progress --out "$DATA/scene_train_s$seed.hdf5"
    done
    # held-out demos (no run trains on them) for `python -m trirelvla_agent.train.heldout`
    .venv/bin/csot-generate --suite scene --split train --episodes-per-task 5 --depth --workers 2 --seed 100 \
      --no-progress --out "$DATA/heldout_s100.hdf5" ;;
  train)
    agent=$2 seed=$3 steps=${4:-$STEPS_DEFAULT}
    .venv/bin/csot-train --agent "$agent" --data "$DATA"/scene_train_s?.hdf5 --recipe scratch --steps "$steps" \
      --batch-size 32 --seed "$seed" --cache-dir "$DATA/cache" --save-every 1000 --log-every 50 \
      --output-dir "runs/train/$agent-s$seed" --resume ;;
  export)
    replan=(--n-action-steps 4)
    [ "$2" = openvla ] && replan=()  # decodes one action per step: no chunk to re-plan
    .venv/bin/python -m trirelvla_agent.train.export "runs/train/$2-s$3" --agent "$2" ${4:+--out "$4"} "${replan[@]}" ;;
  row)
    name=$(basename "${3:-$2}")
    .venv/bin/csot-eval --agent "$2" ${3:+--checkpoint "$3"} --suite all --split all --episodes 30 --num-envs "$WORKERS" \
      --no-progress --out "runs/eval/$name" --submit "leaderboards/submissions/$name.json" \
      --notes "30 episodes of every v2 list (every len/30-th), $WORKERS worker process(es); scratch recipe, 8,000 steps x batch 32; measured by csot-eval, not typed in" ;;
  bars)
    name=$(basename "${3:-$2}")
    .venv/bin/csot-eval --agent "$2" ${3:+--checkpoint "$3"} --suite all --split train --num-envs "$WORKERS" --no-progress \
      --out "runs/eval/$name-train" ;;
  *)
    sed -n '2,17p' "$0"; exit 2 ;;
esac
