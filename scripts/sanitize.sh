#!/usr/bin/env bash
# Builds uavpursuit with AddressSanitizer + UndefinedBehaviorSanitizer (clang, its own build dir) and runs the
# default test suite (ctest -LE slow) under them; any sanitizer report fails the test that made it.
# Usage: scripts/sanitize.sh [ctest args...]       e.g. scripts/sanitize.sh -R Checkpoint
#   BUILD_DIR (default build-asan), JOBS (default 2), NO_TORCH=1 (core only: no LibTorch, no learn tests).
#   FUZZ=1 also builds the fuzz targets in the same dir (scripts/fuzz.sh BUILD_DIR=... then reuses it).
# Results of the last run: docs/integrity.md "Sanitizers".
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build-asan}
jobs=${JOBS:-2}
command -v clang++ > /dev/null || { echo "sanitize: clang++ not found (apt-get install clang)" >&2; exit 2; }
args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DUAVP_SANITIZE=ON -DUAVP_BUILD_BENCH=OFF)
[[ -n "${NO_TORCH:-}" ]] && args+=(-DUAVP_WITH_TORCH=OFF)
[[ -n "${FUZZ:-}" ]] && args+=(-DUAVP_FUZZ=ON)
mkdir -p "$build"  # its configure log inside it (not beside it in the checkout)
cmake -S . -B "$build" "${args[@]}" > "$build/cmake.log" 2>&1 || { cat "$build/cmake.log"; exit 1; }
cmake --build "$build" -j"$jobs"
# halt_on_error: a report is a failure, not a log line. detect_leaks=0: LibTorch's and OpenBLAS's static
# allocations (never freed by design) would fill LeakSanitizer's report; use ASAN_OPTIONS to turn it back on.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=0:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
cd "$build"
ctest -LE slow -j"$jobs" --output-on-failure --timeout 1800 "$@"
