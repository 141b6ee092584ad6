#!/usr/bin/env bash
# The v3 ablation (#12; README, "Ablation of the v3 ingredients"): the v3 recipe of scripts/train_models.sh on
# SCENARIO (default single), seed 0, with each ingredient switched off in turn, all four runs side by side
# within the same wall-time budget each (BUDGET_MINUTES, default 24); then each run's final zip is scored on
# validation episodes (training-evaluation seed stream) by scripts/select_model.py.
#   bash scripts/ablation.sh [SCENARIO]      -> runs/ablation-SCENARIO-*.zip, runs/ablation-SCENARIO.txt
# Variants: full (centralised critic, sequencing features, curriculum), local-critic, no-sequencing,
# no-curriculum (one stage with the last stage's settings).
set -euo pipefail
cd "$(dirname "$0")/.."
name="${1:-single}"
export BUDGET_MINUTES="${BUDGET_MINUTES:-24}"
pre="runs/ablation-$name"
mkdir -p runs/logs
bash scripts/train_models.sh "$name" 0 "$pre-full" > runs/logs/ablation-$name-full.log 2>&1 &
STAGE1_CONFIG=models/configs/ablation-local-critic.yaml bash scripts/train_models.sh "$name" 0 \
  "$pre-local-critic" > runs/logs/ablation-$name-local-critic.log 2>&1 &
STAGE1_CONFIG=models/configs/ablation-no-sequencing.yaml bash scripts/train_models.sh "$name" 0 \
  "$pre-no-sequencing" > runs/logs/ablation-$name-no-sequencing.log 2>&1 &
CURRICULUM=0 bash scripts/train_models.sh "$name" 0 "$pre-no-curriculum" \
  > runs/logs/ablation-$name-no-curriculum.log 2>&1 &
wait
.venv/bin/python scripts/select_model.py "$name" "$pre"-{full,local-critic,no-sequencing,no-curriculum}-s4.zip \
  --episodes 60 | tee "$pre.txt"
