#!/usr/bin/env bash
# Results on a network file (#24): the shipped paper-preset models zero-shot, the network's own model (if
# models/networks/NAME.zip exists), the scripted controller and the sequencer, at 10, 20 and 40 aircraft, with and
# without the cbf layer; EPISODES (default 50) episodes per row, seed 0. Writes
# models/results/networks/NAME/POLICY_LAYER.json (atomically, by `corridorsb3 eval --json`) and prints the table.
#   bash scripts/network_results.sh [FILE]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
file="${1:-scenarios/networks/two-inflows.yaml}"; name="$(basename "$file" .yaml)"
out="models/results/networks/$name"; mkdir -p "$out"
eps="${EPISODES:-50}"
run() {  # LABEL ARGS...
  local label="$1"; shift
  for layer in none cbf; do
    .venv/bin/corridorsb3 eval "$@" --scenario "$file" --agents 10 20 40 --episodes "$eps" --seed 0 \
      --deconfliction "$layer" --no-progress --json "$out/${label}_${layer}.json" > /dev/null
  done
}
for ctrl in scripted sequencer; do run "$ctrl" --policy "$ctrl"; done
for m in single consecutive split; do run "$m" --model "models/$m.zip"; done
if [[ -f "models/networks/$name.zip" ]]; then run "network" --model "models/networks/$name.zip"; fi
.venv/bin/python scripts/network_table.py "$out"/*.json
