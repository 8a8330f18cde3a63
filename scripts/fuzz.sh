#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan) and runs each for N seconds on its seed corpus
# (fuzz/corpus/<target>/; new inputs go to BUILD_DIR/corpus/<target>/, the repo's corpus is not changed).
# Usage: scripts/fuzz.sh [seconds per target (default 60)] [target ...]
#   e.g. scripts/fuzz.sh 600 fuzz_policy_file
#   BUILD_DIR (default build-fuzz), JOBS (default 2), NO_TORCH=1 (the core targets only),
#   RUNS=N: stop each target after N executions (the seconds stay the cap), e.g. RUNS=1000000 scripts/fuzz.sh 7200.
# A crash, a sanitizer report, an exception other than InputError or a multi-line InputError stops a target
# with its input saved as BUILD_DIR/crash-*; the script then exits 1. Prints each target's executions.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
secs=${1:-60}; shift || true
build=${BUILD_DIR:-build-fuzz}
jobs=${JOBS:-2}
command -v clang++ > /dev/null || { echo "fuzz: clang++ not found (scripts/setup.sh --fuzz)" >&2; exit 2; }
args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DUAVP_SANITIZE=ON -DUAVP_FUZZ=ON
      -DUAVP_BUILD_BENCH=OFF)
[[ -n "${NO_TORCH:-}" ]] && args+=(-DUAVP_WITH_TORCH=OFF)
mkdir -p "$build"  # its configure log inside it (not beside it in the checkout)
cmake -S . -B "$build" "${args[@]}" > "$build/cmake.log" 2>&1 || { cat "$build/cmake.log"; exit 1; }
targets=("$@")
if (( ${#targets[@]} == 0 )); then
  for f in fuzz/fuzz_*.cc; do
    t=$(basename "$f" .cc)
    [[ -n "${NO_TORCH:-}" ]] && ! grep -q "$t" <<< "fuzz_scenario fuzz_episodes_csv fuzz_trajectory_csv fuzz_study_dir fuzz_evader_file" && continue
    targets+=("$t")
  done
fi
cmake --build "$build" -j"$jobs" --target "${targets[@]}"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
failed=0
for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t"
  log="$build/$t.log"
  # -rss_limit_mb: a header asking for gigabytes is a finding; -timeout: so is an input taking seconds.
  runs=()
  [[ -n "${RUNS:-}" ]] && runs=(-runs="$RUNS")
  if (cd "$build" && "./fuzz/$t" -max_total_time="$secs" "${runs[@]}" -rss_limit_mb=2048 -timeout=10 -max_len=262144 \
        -print_final_stats=1 "corpus/$t" "$root/fuzz/corpus/$t") > "$log" 2>&1; then
    status=ok
  else
    status=FAILED; failed=1
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  took=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "$secs")
  echo "$t: $status, $execs executions in ${took} s, coverage $cov edges (log $log)"
  [[ $status == FAILED ]] && grep -m5 -E "ERROR|finding|terminate|Assertion|SUMMARY|deadly|crash-" "$log" || true
done
exit $failed
