#!/usr/bin/env bash
# Train one v3 model (#12) through the four curriculum stages of models/configs/ctde-stage*.yaml, within a
# 59-minute wall-time budget for all stages together. Each stage is capped twice: by its agent-step total and by
# the run's cumulative wall time (--max-minutes counts the resumed stages too), so every stage's share of the
# budget is known in advance: route 22 min, separation to 34, 5 aircraft to 46, up to 10 aircraft to 59.
#   bash scripts/train_models.sh SCENARIO [SEED] [OUT_PREFIX]
# CORRIDORSB3 names another corridorsb3 command (default .venv/bin/corridorsb3), e.g. one that runs a frozen
# copy of the package, so that editing the source cannot change a run between its stages.
set -euo pipefail
cd "$(dirname "$0")/.."
name="$1"; seed="${2:-0}"; out="${3:-runs/v3-$name}"
cli=(${CORRIDORSB3:-.venv/bin/corridorsb3} train --scenario "$name" --seed "$seed" --no-progress)
"${cli[@]}" --config models/configs/ctde-stage1-route.yaml --timesteps 3000000 --max-minutes 22 --out "$out-s1.zip"
"${cli[@]}" --resume "$out-s1.zip" --config models/configs/ctde-stage2-separation.yaml --timesteps 4600000 \
  --max-minutes 34 --out "$out-s2.zip"
"${cli[@]}" --resume "$out-s2.zip" --config models/configs/ctde-stage3-fleet5.yaml --timesteps 6200000 \
  --max-minutes 46 --out "$out-s3.zip"
"${cli[@]}" --resume "$out-s3.zip" --config models/configs/ctde-stage4-fleet10.yaml --timesteps 8000000 \
  --max-minutes 59 --out "$out-s4.zip"
