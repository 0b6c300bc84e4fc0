#!/usr/bin/env bash
# Set up (tools/setup.sh), then run the C++ unit tests (ctest) and the Python tests (pytest).
# Exits non-zero on any failure. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export PATH="$PWD/.venv/bin:$PATH"  # the installed console scripts and rfppo-plan
status=0
echo "== C++ tests (ctest)"
.venv/bin/ctest --test-dir build/py --output-on-failure -j2 || status=1
echo "== Python tests (pytest)"
.venv/bin/python -m pytest -q "$@" || status=1
exit $status
