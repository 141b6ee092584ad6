#!/usr/bin/env bash
# The #22 ablation (item 6; docs/results.md, "Ablation of the warm-started recipe"): the recipe of the shipped
# single model (models/configs/ws-sequencer-gap.yaml) on SCENARIO (default single), seed 0, and five variants that
# each change one ingredient (models/configs/ablation-ws-*.yaml: no teacher, the scripted teacher, no DAgger,
# no reward terms, a local critic). Two runs side by side, BUDGET_MINUTES each (default 28, the warm start
# included); then each run's final zip is scored on validation episodes by scripts/select_model.py.
#   bash scripts/ablation_warm.sh [SCENARIO]   -> runs/abl-ws-SCENARIO-*.zip, runs/abl-ws-SCENARIO.txt
# Environment: CORRIDORSB3 and PYTHON run another copy of the package (defaults .venv/bin/corridorsb3,
# .venv/bin/python); VARIANTS, a subset in that order.
set -euo pipefail
cd "$(dirname "$0")/.."
name="${1:-single}"
export BUDGET_MINUTES="${BUDGET_MINUTES:-28}"
variants=(${VARIANTS:-full no-teacher scripted-teacher no-dagger no-reward-terms local-critic})
pre="runs/abl-ws-$name"
mkdir -p runs/logs
config_of() { [ "$1" = full ] && echo models/configs/ws-sequencer-gap.yaml || echo "models/configs/ablation-ws-$1.yaml"; }
for ((i = 0; i < ${#variants[@]}; i += 2)); do
  for v in "${variants[@]:i:2}"; do
    CONFIG="$(config_of "$v")" bash scripts/train_warm.sh "$name" 0 "$pre-$v" > "runs/logs/abl-ws-$name-$v.log" 2>&1 &
  done
  wait
done
zips=(); for v in "${variants[@]}"; do zips+=("$pre-$v.zip"); done
${PYTHON:-.venv/bin/python} scripts/select_model.py "$name" "${zips[@]}" --episodes 60 | tee "$pre.txt"
