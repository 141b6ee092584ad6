#!/usr/bin/env bash
# Train the network model (#24) on a network file within a wall-time budget for both stages (58 minutes by
# default): the routes with 5 aircraft to 29 minutes, then the file's 20 aircraft to 58.
#   bash scripts/train_network.sh [FILE] [SEED] [OUT_PREFIX]
# Environment: BUDGET_MINUTES (default 58); CORRIDORSB3, another corridorsb3 command (default
# .venv/bin/corridorsb3), e.g. one that runs a frozen copy of the package.
set -euo pipefail
cd "$(dirname "$0")/.."
file="${1:-scenarios/networks/two-inflows.yaml}"; seed="${2:-0}"; out="${3:-runs/net-$(basename "$file" .yaml)}"
budget="${BUDGET_MINUTES:-58}"
half=$(awk -v b="$budget" 'BEGIN { printf "%g", b / 2 }')
cli=(${CORRIDORSB3:-.venv/bin/corridorsb3} train --scenario "$file" --seed "$seed" --no-progress --force)
"${cli[@]}" --config models/configs/network-stage1.yaml --timesteps 20000000 --max-minutes "$half" --out "$out-s1.zip"
"${cli[@]}" --resume "$out-s1.zip" --config models/configs/network-stage2.yaml --timesteps 40000000 \
  --max-minutes "$budget" --out "$out-s2.zip"
