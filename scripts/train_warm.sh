#!/usr/bin/env bash
# Train one warm-started model (#22): models/configs/ws-sequencer.yaml (clone the sequencer, then PPO with a
# decaying imitation term, 3 aircraft), one stage within a wall-time budget (58 minutes by default, the warm
# start included).
#   bash scripts/train_warm.sh SCENARIO [SEED] [OUT_PREFIX]
# Environment: BUDGET_MINUTES (default 58); CONFIG (default models/configs/ws-sequencer.yaml); CORRIDORSB3,
# another corridorsb3 command (default .venv/bin/corridorsb3), e.g. one that runs a frozen copy of the package.
set -euo pipefail
cd "$(dirname "$0")/.."
name="$1"; seed="${2:-0}"; out="${3:-runs/ws-$name}"
${CORRIDORSB3:-.venv/bin/corridorsb3} train --scenario "$name" --seed "$seed" --no-progress \
  --config "${CONFIG:-models/configs/ws-sequencer.yaml}" --timesteps 20000000 --max-minutes "${BUDGET_MINUTES:-58}" \
  --out "$out.zip"
