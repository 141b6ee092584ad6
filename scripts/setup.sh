#!/usr/bin/env bash
# Create .venv (once) and install corridorsb3 with its test extra, torch pinned by constraints.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-$(command -v python3.11 || command -v python3)}"
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
# Re-install only when the package metadata changed since the last install.
stamp=.venv/.corridorsb3-installed
want=$(cat setup.cfg constraints.txt pyproject.toml | sha256sum | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test]' 2>&1 \
    | grep -v "^WARNING: Location" || true
  .venv/bin/python -c "import corridorsb3, torch, stable_baselines3, supersuit, pettingzoo, torchrl, tensordict, benchmarl"
  echo "$want" > "$stamp"
fi
