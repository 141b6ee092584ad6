#!/usr/bin/env bash
# Set up (if needed) and run the test suite. Extra arguments go to pytest.
# One pytest worker per core (pytest-xdist), each test file whole on one worker, so that a module's fixtures are
# built once; at most 4 workers (each imports torch and Ray). PYTEST_WORKERS overrides the count (0: one process, as
# `-s` and `--pdb` need).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/python -m pytest -q -n "${PYTEST_WORKERS:-auto}" --maxprocesses 4 --dist loadfile "$@" tests
