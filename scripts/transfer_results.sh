#!/usr/bin/env bash
# Transfer to layouts a model did not train on (#22, #32): the generalist (models/general.zip), each specialist
# (models/single.zip, consecutive.zip, split.zip, networks/two-inflows.zip), the sequencer and the scripted
# controller fly every network of the held-out suite (scenarios/networks/held-out/, its drawn/ members included)
# and the three paper scenarios, at AGENTS (default 5 and 10) aircraft, EPISODES (default 100) episodes per row,
# seed 0, each model in its own setting. Writes models/results/transfer/LAYOUT/LABEL.json (atomically, by
# `corridorsb3 eval --json`), then the summary table (scripts/transfer_table.py).
#   bash scripts/transfer_results.sh [LAYOUT ...]    (a network file or a scenario name; default: the suite and
#                                                     single, consecutive, split)
# Environment: EPISODES, AGENTS, MODELS (default "general single consecutive split networks/two-inflows": zips
# under MODEL_DIR, default models/; a missing zip is skipped with a note), CONTROLLERS (default "sequencer
# scripted"; set and empty: none), SETTING (default paper: the controllers' setting; authors-code writes to
# models/results/transfer-authors-code/ and reads MODEL_DIR models/authors-code/ by default), CORRIDORSB3
# (default .venv/bin/corridorsb3).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
eps="${EPISODES:-100}"; agents=(${AGENTS:-5 10}); setting="${SETTING:-paper}"
if [ "$setting" = paper ]; then root=models/results/transfer; dir="${MODEL_DIR:-models}"; else
  root="models/results/transfer-$setting"; dir="${MODEL_DIR:-models/$setting}"; fi
cli=${CORRIDORSB3:-.venv/bin/corridorsb3}
if [ "$#" -gt 0 ]; then layouts=("$@"); else
  layouts=(scenarios/networks/held-out/*.yaml scenarios/networks/held-out/drawn/*.yaml single consecutive split); fi
for layout in "${layouts[@]}"; do
  out="$root/$(basename "$layout" .yaml)"; mkdir -p "$out"
  for m in ${MODELS:-general single consecutive split networks/two-inflows}; do
    zip="$dir/$m.zip"
    if [ ! -f "$zip" ]; then echo "note: no $zip; skipped" >&2; continue; fi
    $cli eval --model "$zip" --scenario "$layout" --agents "${agents[@]}" --episodes "$eps" --seed 0 \
      --no-progress --json "$out/$(basename "$m").json" > /dev/null
  done
  for c in ${CONTROLLERS-sequencer scripted}; do
    $cli eval --policy "$c" --setting "$setting" --scenario "$layout" --agents "${agents[@]}" --episodes "$eps" --seed 0 \
      --no-progress --json "$out/$c.json" > /dev/null
  done
  echo "done: $layout" >&2
done
.venv/bin/python scripts/transfer_table.py "$root"
