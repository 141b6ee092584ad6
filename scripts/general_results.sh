#!/usr/bin/env bash
# The generalist on the paper's three scenarios (#32's bar: at least as many Table 1 cells as the specialists it
# would replace): models/general.zip on single, consecutive and split, seeds 0, 1 and 2, 100 episodes per row ->
# models/results/general/NAME_seedS.json; then, per seed, the cells it meets and those of the specialists
# (models/results/NAME_seedS.json, written by scripts/results.sh), each by scripts/compare_paper.py.
#   bash scripts/general_results.sh [paper|setting-authors-code]
#   setting-authors-code: models/authors-code/general.zip in the authors' whole setting ->
#   models/results/setting-authors-code/general/, beside models/results/setting-authors-code/NAME_seedS.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
which="${1:-paper}"
case "$which" in
  paper) zip=models/general.zip; sub=""; flags=() ;;
  setting-authors-code) zip=models/authors-code/general.zip; sub="setting-authors-code/"; flags=(--setting authors-code) ;;
  *) echo "general_results.sh: paper or setting-authors-code, not $which" >&2; exit 2 ;;
esac
out="models/results/${sub}general"; mkdir -p "$out" runs
for seed in 0 1 2; do
  for name in single consecutive split; do
    .venv/bin/corridorsb3 eval --model "$zip" --scenario "$name" "${flags[@]}" --agents 3 5 10 --episodes 100 \
      --seed "$seed" --no-progress --json "$out/${name}_seed${seed}.json" > /dev/null
  done
  .venv/bin/python scripts/compare_paper.py "$out/"{single,consecutive,split}_seed${seed}.json \
    --baseline "models/results/${sub}scripted_"{single,consecutive,split}_seed${seed}.json \
    > "runs/compare_general_${which}_seed${seed}.md"
  echo "$which, seed $seed, generalist: $(tail -1 "runs/compare_general_${which}_seed${seed}.md")"
  .venv/bin/python scripts/compare_paper.py "models/results/${sub}"{single,consecutive,split}_seed${seed}.json \
    > "runs/compare_specialists_${which}_seed${seed}.md"
  echo "$which, seed $seed, specialists: $(tail -1 "runs/compare_specialists_${which}_seed${seed}.md")"
done
