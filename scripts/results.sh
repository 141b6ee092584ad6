#!/usr/bin/env bash
# Re-evaluate the shipped models and the two baseline controllers (scripted, sequencer) on seeds 0, 1 and 2 (100 episodes per row) under both
# aircraft presets, then print the README's comparison with the paper, one block per preset:
#   paper:        models/NAME.zip             -> models/results/NAME_seedS.json
#   authors-code: models/authors-code/NAME.zip -> models/results/authors-code/NAME_seedS.json (the controllers fly
#                 the authors' aircraft alone: --aircraft authors-code)
#   setting-authors-code: the whole authors' setting (--setting authors-code: their aircraft, no metering, their
#                 spawn); models/authors-code/NAME.zip flown in it -> models/results/setting-authors-code/
# Each file is written atomically by `corridorsb3 eval --json`.
#   bash scripts/results.sh [paper|authors-code|setting-authors-code ...]
# Environment: SCENARIOS (default "single consecutive split") evaluates only those; MODELS=0 re-runs only the
# controllers' rows (keeping the models' files), CONTROLLERS=0 only the models'; the comparison is printed once all
# three of a seed are there.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
presets=("${@:-paper authors-code}"); presets=(${presets[@]})
mkdir -p runs
for preset in "${presets[@]}"; do
  if [[ "$preset" == paper ]]; then sub=""; else sub="$preset/"; fi
  flown=(--aircraft "$preset"); models="models/$sub"
  if [[ "$preset" == setting-* ]]; then flown=(--setting "${preset#setting-}"); models="models/${preset#setting-}/"; fi
  mkdir -p "models/results/$sub"
  for name in ${SCENARIOS:-single consecutive split}; do
    for seed in 0 1 2; do
      if [[ "${MODELS:-1}" != 0 ]]; then
        model_flags=(); [[ "$preset" == setting-* ]] && model_flags=("${flown[@]}")
        .venv/bin/corridorsb3 eval --model "$models$name.zip" "${model_flags[@]}" --agents 3 5 10 --episodes 100 \
          --seed "$seed" --no-progress --json "models/results/$sub${name}_seed${seed}.json" > /dev/null
      fi
      [[ "${CONTROLLERS:-1}" == 0 ]] && continue
      for ctrl in scripted sequencer; do
        .venv/bin/corridorsb3 eval --policy "$ctrl" "${flown[@]}" --scenario "$name" --agents 3 5 10 \
          --episodes 100 --seed "$seed" --no-progress --json "models/results/${sub}${ctrl}_${name}_seed${seed}.json" \
          > /dev/null
      done
    done
  done
  for seed in 0 1 2; do
    ls "models/results/$sub"{single,consecutive,split}_seed${seed}.json > /dev/null 2>&1 || continue
    .venv/bin/python scripts/compare_paper.py "models/results/$sub"{single,consecutive,split}_seed${seed}.json \
      --baseline "models/results/${sub}scripted_"{single,consecutive,split}_seed${seed}.json \
      --sequencer "models/results/${sub}sequencer_"{single,consecutive,split}_seed${seed}.json \
      > "runs/compare_${preset}_seed${seed}.md"
    tail -1 "runs/compare_${preset}_seed${seed}.md" | sed "s/^/$preset, seed ${seed}: /"
    .venv/bin/python scripts/sequencer_goal.py "models/results/${sub}sequencer_"{single,consecutive,split}_seed${seed}.json \
      --baseline "models/results/${sub}scripted_"{single,consecutive,split}_seed${seed}.json \
      > "runs/sequencer_${preset}_seed${seed}.md"
    tail -1 "runs/sequencer_${preset}_seed${seed}.md" | sed "s/^/$preset, seed ${seed}: /"
  done
done
