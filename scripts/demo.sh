#!/usr/bin/env bash
# Set up (if needed), then the main job: evaluate a shipped model on a few episodes and draw one of them.
#   bash scripts/demo.sh [single|consecutive|split]     (default: consecutive)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
scenario="${1:-consecutive}"
mkdir -p runs
.venv/bin/corridorsb3 eval --model "models/$scenario.zip" --agents 3 5 --episodes 10 --seed 0 --no-progress
.venv/bin/corridorsb3 plot --model "models/$scenario.zip" --agents 5 --seed 0 --out "runs/$scenario.png"
