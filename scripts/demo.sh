#!/usr/bin/env bash
# Set up (if needed) and run the main job. Extra arguments go to `corridorsb3 demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/corridorsb3 demo "$@"
