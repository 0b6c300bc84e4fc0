#!/usr/bin/env bash
# Set up (tools/setup.sh), then run the C++ unit tests (ctest) and the Python tests (pytest).
# Exits non-zero on any failure. Extra arguments go to pytest.
#   bash tools/test.sh --sanitize   additionally builds the C++ core, its tests and rfppo-plan
#                                   with AddressSanitizer + UndefinedBehaviorSanitizer (leaks
#                                   included) in build/asan and runs ctest there.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=0
if [ "${1:-}" = "--sanitize" ]; then
  sanitize=1
  shift
fi
RFPPO_EXTRAS=test,ray bash tools/setup.sh  # the Ray engine's tests need rfppo[ray]
export PATH="$PWD/.venv/bin:$PATH"  # the installed console scripts and rfppo-plan
status=0
echo "== C++ tests (ctest)"
.venv/bin/ctest --test-dir build/py --output-on-failure -j2 || status=1
if [ "$sanitize" = 1 ]; then
  echo "== C++ tests under ASan + UBSan (build/asan; the C++ tests only: the Python extension is not instrumented)"
  .venv/bin/cmake -S . -B build/asan -G Ninja -DBUILD_TESTING=ON -DRFPPO_BUILD_PYTHON=OFF \
    -DRFPPO_SANITIZE=address,undefined -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_MAKE_PROGRAM="$PWD/.venv/bin/ninja" >/dev/null
  .venv/bin/cmake --build build/asan -j2 >/dev/null
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    .venv/bin/ctest --test-dir build/asan --output-on-failure -j2 || status=1
fi
echo "== Python tests (pytest)"
.venv/bin/python -m pytest -q "$@" || status=1
exit $status
