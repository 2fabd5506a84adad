#!/usr/bin/env bash
# Regenerate the demonstrations and train learned agents with the from-scratch recipe at one sample budget.
#
#   bash scripts/train_agents.sh data                      # 700 expert demos with depth (4 x 25 per task) + 35
#                                                          # held-out ones, 10-20 min
#   bash scripts/train_agents.sh train AGENT SEED [STEPS]  # csot-train --recipe scratch, batch 32, resumable
#   bash scripts/train_agents.sh export AGENT SEED [DIR]   # fp16 weights (default: trirelvla_agent/weights/AGENT/),
#                                                          # re-planning after 4 actions of each chunk
#   bash scripts/train_agents.sh row AGENT [DIR]           # leaderboard row: 30 episodes of every list, WORKERS=2
#   bash scripts/train_agents.sh carry AGENT [DIR]         # the row on the current lists from its run on earlier
#                                                          # ones: plays only the lists that were redrawn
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
LISTS=$(.venv/bin/python -c "from csot_bench.episodes.lists import EPISODE_LIST_VERSION as v; print(v)")

row() {  # row NAME OUT AGENT [DIR] [NOTE]: 30 episodes of every list into OUT, the submission NAME.json
  local name=$1 out=$2 agent=$3 dir=${4:-} note=${5:-}
  .venv/bin/csot-eval --agent "$agent" ${dir:+--checkpoint "$dir"} --suite all --split all --episodes 30 \
    --num-envs "$WORKERS" --no-progress --out "$out" --submit "leaderboards/submissions/$name.json" \
    --notes "30 episodes of every $LISTS list (every len/30-th)$note, $WORKERS worker process(es); scratch recipe, 8,000 steps x batch 32; measured by csot-eval, not typed in"
}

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
    row "$name" "runs/eval/$name" "$2" "${3:-}" ;;
  carry)
    name=$(basename "${3:-$2}")
    [ -d "runs/eval/$name-$LISTS" ] || .venv/bin/csot-eval carry "runs/eval/$name" --out "runs/eval/$name-$LISTS"
    row "$name" "runs/eval/$name-$LISTS" "$2" "${3:-}" \
      "; the lists unchanged since the run in runs/eval/$name carried over from it by csot-eval carry" ;;
  bars)
    name=$(basename "${3:-$2}")
    .venv/bin/csot-eval --agent "$2" ${3:+--checkpoint "$3"} --suite all --split train --num-envs "$WORKERS" --no-progress \
      --out "runs/eval/$name-train" ;;
  *)
    sed -n '2,19p' "$0"; exit 2 ;;
esac
