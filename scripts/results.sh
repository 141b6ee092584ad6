#!/usr/bin/env bash
# Re-evaluate the shipped models (seeds 0, 1, 2) and the scripted baseline (seed 0) into models/results/, then
# print the README's comparison with the paper. Each file is written atomically by `corridorsb3 eval --json`.
#   bash scripts/results.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
for name in single consecutive split; do
  for seed in 0 1 2; do
    .venv/bin/corridorsb3 eval --model "models/$name.zip" --agents 3 5 10 --episodes 100 --seed "$seed" \
      --no-progress --json "models/results/${name}_seed${seed}.json" > /dev/null
  done
  .venv/bin/corridorsb3 eval --policy scripted --scenario "$name" --agents 3 5 10 --episodes 100 --seed 0 \
    --no-progress --json "models/results/scripted_${name}_seed0.json" > /dev/null
done
for seed in 0 1 2; do
  .venv/bin/python scripts/compare_paper.py models/results/{single,consecutive,split}_seed${seed}.json \
    --baseline models/results/scripted_{single,consecutive,split}_seed0.json > "runs/compare_seed${seed}.md"
  tail -1 "runs/compare_seed${seed}.md" | sed "s/^/seed ${seed}: /"
done
