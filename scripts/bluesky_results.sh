#!/usr/bin/env bash
# Fly the three shipped models and the sequencer in BlueSky and in the package's engine on the same seeds (3, 5
# and 10 aircraft, 20 episodes per row, seed 0), under both aircraft presets; then the deconfliction comparison:
# each shipped model with BlueSky's RESO MVP (our layers off) and with our mvp layer (BlueSky's resolution off).
#   bash scripts/bluesky_results.sh [paper|authors-code ...]
#   -> models/results/bluesky/{PRESET}_{POLICY}_{SCENARIO}.json and {PRESET}_{SCENARIO}_{reso-mvp|layer-mvp}.json
# then prints the BlueSky tables (scripts/bluesky_table.py). Each file is written atomically by
# `corridorsb3 bluesky --json`. Environment: EPISODES (default 20), SCENARIOS (default "single consecutive split").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
presets=("${@:-paper authors-code}"); presets=(${presets[@]})
out=models/results/bluesky
mkdir -p "$out" runs/bluesky
ep=${EPISODES:-20}
# One BlueSky folder for all runs: its navigation cache is built once (later starts take 6 s, not 15).
bs=(--bluesky-dir runs/bluesky --no-progress --episodes "$ep" --seed 0)
for preset in "${presets[@]}"; do
  if [[ "$preset" == paper ]]; then sub=""; else sub="$preset/"; fi
  for name in ${SCENARIOS:-single consecutive split}; do
    .venv/bin/corridorsb3 bluesky --model "models/$sub$name.zip" --agents 3 5 10 --compare "${bs[@]}" \
      --json "$out/${preset}_model_${name}.json" > /dev/null
    .venv/bin/corridorsb3 bluesky --policy sequencer --aircraft "$preset" --scenario "$name" --agents 3 5 10 \
      --compare "${bs[@]}" --json "$out/${preset}_sequencer_${name}.json" > /dev/null
    .venv/bin/corridorsb3 bluesky --model "models/$sub$name.zip" --agents 5 10 --resolution mvp "${bs[@]}" \
      --json "$out/${preset}_${name}_reso-mvp.json" > /dev/null
    .venv/bin/corridorsb3 bluesky --model "models/$sub$name.zip" --agents 5 10 --deconfliction mvp "${bs[@]}" \
      --json "$out/${preset}_${name}_layer-mvp.json" > /dev/null
  done
done
.venv/bin/python scripts/bluesky_table.py "$out"
