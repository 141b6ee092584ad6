#!/usr/bin/env bash
# Train one warm-started model (#22): models/configs/ws-sequencer.yaml (clone the sequencer, then PPO with a
# decaying imitation term, 3 aircraft), one stage within a wall-time budget (58 minutes by default, the warm
# start included).
#   bash scripts/train_warm.sh SCENARIO [SEED] [OUT_PREFIX]     -> OUT_PREFIX.zip (default runs/ws-SCENARIO)
# Environment: BUDGET_MINUTES (default 58); CONFIG (default models/configs/ws-sequencer.yaml); CORRIDORSB3,
# another corridorsb3 command (default .venv/bin/corridorsb3), e.g. one that runs a frozen copy of the package;
# TRAIN_ARGS, more options of the first stage (e.g. --compile); MIXED_MINUTES (default 0): the budget's last
# that many minutes are a second stage resumed from the first with copies of 3, 5 and 10 aircraft
# (models/configs/mixed-stage.yaml) -> OUT_PREFIX-mixed.zip.
set -euo pipefail
cd "$(dirname "$0")/.."
name="$1"; seed="${2:-0}"; out="${3:-runs/ws-$name}"
budget="${BUDGET_MINUTES:-58}"; mixed="${MIXED_MINUTES:-0}"
first=$(awk -v b="$budget" -v m="$mixed" 'BEGIN { printf "%g", b - m }')
cli=(${CORRIDORSB3:-.venv/bin/corridorsb3} train --scenario "$name" --seed "$seed" --no-progress --force)
"${cli[@]}" --config "${CONFIG:-models/configs/ws-sequencer.yaml}" --timesteps 20000000 --max-minutes "$first" \
  ${TRAIN_ARGS:-} --out "$out.zip"
if [ "$mixed" != 0 ]; then
  "${cli[@]}" --resume "$out.zip" --config models/configs/mixed-stage.yaml --timesteps 40000000 \
    --max-minutes "$budget" --out "$out-mixed.zip"
fi
