#!/usr/bin/env bash
# Transfer to layouts no model trained on (#22's bar): the shipped paper-preset models and the v1 models they
# replaced, where they differ (their zips from commit 7bad997, extracted to runs/v1/ by `git show`) fly the held-out network files
# zero-shot at 3, 5 and 10 aircraft, EPISODES (default 100) episodes per row, seed 0. Writes
# models/results/transfer/LAYOUT/LABEL.json (atomically, by `corridorsb3 eval --json`) and prints one table per
# layout.
#   bash scripts/transfer_results.sh [FILE.yaml ...]    (default scenarios/networks/held-out/*.yaml)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
files=("${@:-scenarios/networks/held-out/dogleg.yaml scenarios/networks/held-out/long-single.yaml}"); files=(${files[@]})
eps="${EPISODES:-100}"
mkdir -p runs/v1
for m in single consecutive split; do
  [[ -f "runs/v1/$m.zip" ]] || { git show "7bad997:models/$m.zip" > "runs/v1/$m.zip.tmp" && mv "runs/v1/$m.zip.tmp" "runs/v1/$m.zip"; }
done
for file in "${files[@]}"; do
  out="models/results/transfer/$(basename "$file" .yaml)"; mkdir -p "$out"
  for m in single consecutive split; do
    labels=("$m"); cmp -s "models/$m.zip" "runs/v1/$m.zip" || labels+=("v1-$m")   # split ships v1 itself
    for label in "${labels[@]}"; do
      zip="models/$m.zip"; [[ "$label" == v1-* ]] && zip="runs/v1/$m.zip"
      .venv/bin/corridorsb3 eval --model "$zip" --scenario "$file" --agents 3 5 10 --episodes "$eps" --seed 0 \
        --no-progress --json "$out/$label.json" > /dev/null
    done
  done
  echo "## $(basename "$file" .yaml)"
  .venv/bin/python scripts/network_table.py "$out"/*.json
done
