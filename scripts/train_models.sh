#!/usr/bin/env bash
# Train one v3 model (#12) through the four curriculum stages of models/configs/ctde-stage*.yaml, within a
# wall-time budget for all stages together (59 minutes by default). Each stage is capped twice: by its
# agent-step total and by the run's cumulative wall time (--max-minutes counts the resumed stages too), so every
# stage's share of the budget is known in advance: of 59 minutes, route 22, separation to 34, 5 aircraft to 46,
# up to 10 aircraft to 59 (3.0M, 4.6M, 6.2M and 8.0M agent-steps; both scale with the budget).
#   bash scripts/train_models.sh SCENARIO [SEED] [OUT_PREFIX]
# Environment:
#   BUDGET_MINUTES  all stages together (default 59)
#   STAGE1_CONFIG   the first stage's config (default models/configs/ctde-stage1-route.yaml); an ablation
#                   changes one ingredient there
#   CURRICULUM=0    one stage with the last stage's settings (models/configs/ablation-no-curriculum.yaml) for
#                   the whole budget, instead of the four
#   CORRIDORSB3     another corridorsb3 command (default .venv/bin/corridorsb3), e.g. one that runs a frozen
#                   copy of the package, so that editing the source cannot change a run between its stages
set -euo pipefail
cd "$(dirname "$0")/.."
name="$1"; seed="${2:-0}"; out="${3:-runs/v3-$name}"
budget="${BUDGET_MINUTES:-59}"
stage1="${STAGE1_CONFIG:-models/configs/ctde-stage1-route.yaml}"
steps() { awk -v b="$budget" -v x="$1" 'BEGIN { printf "%d", x * b / 59 }'; }
minutes() { awk -v b="$budget" -v x="$1" 'BEGIN { printf "%g", x * b / 59 }'; }
cli=(${CORRIDORSB3:-.venv/bin/corridorsb3} train --scenario "$name" --seed "$seed" --no-progress --force)
if [[ "${CURRICULUM:-1}" == 0 ]]; then
  "${cli[@]}" --config models/configs/ablation-no-curriculum.yaml --timesteps "$(steps 8000000)" \
    --max-minutes "$budget" --out "$out-s4.zip"
  exit 0
fi
"${cli[@]}" --config "$stage1" --timesteps "$(steps 3000000)" --max-minutes "$(minutes 22)" --out "$out-s1.zip"
"${cli[@]}" --resume "$out-s1.zip" --config models/configs/ctde-stage2-separation.yaml \
  --timesteps "$(steps 4600000)" --max-minutes "$(minutes 34)" --out "$out-s2.zip"
"${cli[@]}" --resume "$out-s2.zip" --config models/configs/ctde-stage3-fleet5.yaml \
  --timesteps "$(steps 6200000)" --max-minutes "$(minutes 46)" --out "$out-s3.zip"
"${cli[@]}" --resume "$out-s3.zip" --config models/configs/ctde-stage4-fleet10.yaml \
  --timesteps "$(steps 8000000)" --max-minutes "$budget" --out "$out-s4.zip"
