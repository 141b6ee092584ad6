#!/usr/bin/env bash
# Train one authors-code model (#21): the v4 stages (route with 3 aircraft, then 5, then mixed 3/5/10, then 3
# again) with the aircraft preset `authors-code`, within a wall-time budget for all stages together (58 minutes
# by default). Each stage is capped by its agent-step total and by the run's cumulative wall time (--max-minutes
# counts the resumed stages too): of 58 minutes, route 20, 5 aircraft to 36, mixed to 48, 3 aircraft to 58.
#   bash scripts/train_authors_code.sh SCENARIO [SEED] [OUT_PREFIX]
# Environment: BUDGET_MINUTES (default 58); CORRIDORSB3, another corridorsb3 command (default
# .venv/bin/corridorsb3), e.g. one that runs a frozen copy of the package.
set -euo pipefail
cd "$(dirname "$0")/.."
name="$1"; seed="${2:-0}"; out="${3:-runs/ac-$name}"
budget="${BUDGET_MINUTES:-58}"
steps() { awk -v b="$budget" -v x="$1" 'BEGIN { printf "%d", x * b / 58 }'; }
minutes() { awk -v b="$budget" -v x="$1" 'BEGIN { printf "%g", x * b / 58 }'; }
cli=(${CORRIDORSB3:-.venv/bin/corridorsb3} train --scenario "$name" --seed "$seed" --no-progress --force)
"${cli[@]}" --config models/configs/ac-stage1-route.yaml --timesteps "$(steps 3000000)" \
  --max-minutes "$(minutes 20)" --out "$out-s1.zip"
"${cli[@]}" --resume "$out-s1.zip" --config models/configs/fleet5-stage2.yaml --timesteps "$(steps 5400000)" \
  --max-minutes "$(minutes 36)" --out "$out-s2.zip"
"${cli[@]}" --resume "$out-s2.zip" --config models/configs/mixed-stage.yaml --timesteps "$(steps 7200000)" \
  --max-minutes "$(minutes 48)" --out "$out-s3.zip"
"${cli[@]}" --resume "$out-s3.zip" --config models/configs/fleet3-stage.yaml --timesteps "$(steps 9000000)" \
  --max-minutes "$budget" --out "$out-s4.zip"
