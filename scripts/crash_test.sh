#!/usr/bin/env bash
# Crash safety (docs/integrity.md "Crash safety"): kills `uavpursuit train` (and `experiment`) with SIGKILL at
# random moments, resumes until the run finishes, and checks that the result is bit-identical to an
# uninterrupted run's and that no resume ever refused or accepted a damaged file. Half of the kills land at
# random moments (timing), half inside a checkpoint write (UAVP_CRASH_POINT: after the temporary file is
# written, after it is synced, after the rename; common/atomic_file.cc). Then a full disk: a small tmpfs (root;
# else a file-size limit) as the output directory, where the write that no longer fits must fail with one line
# and leave the last good checkpoint and every finished result intact.
# Usage: scripts/crash_test.sh [train trials (default 50)] [experiment trials (default 10)]
#   BIN (default build/uavpursuit), SEED (default 1: the kills' random choices). Prints a summary line per part.
set -euo pipefail
cd "$(dirname "$0")/.."
trials=${1:-50}; exp_trials=${2:-10}
bin=$(realpath "${BIN:-build/uavpursuit}")
RANDOM=${SEED:-1}
tmp=$(mktemp -d); trap 'umount "$tmp/full" 2> /dev/null || true; rm -rf "$tmp"' EXIT
sc=scenarios/3v1_fan.yaml
cfg=fuzz/train_tiny.yaml  # small networks: a 40-episode run takes seconds
episodes=40
fail() { echo "FAIL: $*"; exit 1; }
train() { "$bin" train --scenario "$sc" --algo brnn --config "$cfg" --episodes "$episodes" --seed 5 --set checkpoint_every_episodes=3 "$@"; }

# ---- the reference, twice: training is deterministic by seed ----
t0=$(date +%s.%N)
train --out "$tmp/ref" > /dev/null
t1=$(date +%s.%N)
train --out "$tmp/ref2" > /dev/null
# (checkpoint.pt is not compared: its meta records the run's wall time.)
for f in policy.pt metrics.csv; do
  cmp -s "$tmp/ref/$f" "$tmp/ref2/$f" || fail "two uninterrupted runs differ in $f: training is not deterministic"
done
run_s=$(python3 -c "print(max(0.5, $t1 - $t0))")
echo "reference: $episodes episodes in ${run_s} s; a second run is bit-identical (policy.pt, metrics.csv)"

# Runs `train` in $1 until it finishes, killing it per $2 (time|point) at each of up to 6 attempts; prints
# the number of kills. A resume that exits with anything but success or SIGKILL fails the test.
kill_until_done() {
  local dir=$1 mode=$2 kills=0 rc
  while :; do
    local args=(--out "$dir")
    [[ -f "$dir/checkpoint.pt" ]] && args+=(--resume)
    local env=()
    if (( kills < 6 )) && [[ $mode == point ]]; then
      local stages=(written synced renamed)
      env=(UAVP_CRASH_POINT="checkpoint.pt:${stages[RANDOM % 3]}:$(( 1 + RANDOM % 4 ))")
    fi
    set +e
    if (( kills < 6 )) && [[ $mode == time ]]; then
      env "${env[@]}" "$bin" train --scenario "$sc" --algo brnn --config "$cfg" --episodes "$episodes" --seed 5 \
          --set checkpoint_every_episodes=3 "${args[@]}" > "$dir.log" 2>&1 &
      local pid=$!
      sleep "$(python3 -c "import random; random.seed($RANDOM); print(random.uniform(0.05, $run_s))")"
      kill -9 "$pid" 2> /dev/null
      wait "$pid"; rc=$?
    else
      env "${env[@]}" "$bin" train --scenario "$sc" --algo brnn --config "$cfg" --episodes "$episodes" --seed 5 \
          --set checkpoint_every_episodes=3 "${args[@]}" > "$dir.log" 2>&1
      rc=$?
    fi
    set -e
    if (( rc == 0 )); then echo "$kills"; return 0; fi
    (( rc == 137 )) || { cat "$dir.log" >&2; fail "train exited $rc (not killed, not finished) in $dir"; }
    kills=$((kills + 1))
  done
}

total_kills=0
for ((i = 1; i <= trials; i++)); do
  mode=$([[ $((i % 2)) -eq 0 ]] && echo point || echo time)
  d="$tmp/t$i"
  k=$(kill_until_done "$d" "$mode")
  total_kills=$((total_kills + k))
  for f in policy.pt metrics.csv; do
    cmp -s "$d/$f" "$tmp/ref/$f" || fail "trial $i ($mode, $k kills): $f differs from the uninterrupted run's"
  done
  leftovers=$(ls "$d" | grep '\.tmp\.' || true)
  [[ -z "$leftovers" ]] || fail "trial $i: temporary files left: $leftovers"
  rm -rf "$d"
done
echo "train: $trials trials, $total_kills kills (half at random moments, half inside checkpoint writes): all resumed to the uninterrupted result"

# ---- experiment: a two-run study killed at random moments ----
cat > "$tmp/exp.yaml" <<YAML
title: crash test
scenarios:
  - {name: 3v1_fan, file: $PWD/scenarios/3v1_fan.yaml, episodes: 20}
methods:
  - {name: brnn, algo: brnn, config: $PWD/$cfg}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1, 2]
eval: {episodes: 8, seed: 7}
parallel_runs: 1
YAML
# An array, not a function: `function &` would background a subshell, and killing that subshell left the
# uavpursuit process running (until the revision after 2ce2ff8 the kills of this part could miss it).
experiment=("$bin" experiment --config "$tmp/exp.yaml" --no-figures --set methods.brnn.overrides.checkpoint_every_episodes=2)
t0=$(date +%s.%N)
"${experiment[@]}" --out "$tmp/eref" > /dev/null
t1=$(date +%s.%N)
exp_s=$(python3 -c "print(max(0.5, $t1 - $t0))")
results() { (cd "$1" && find eval runs -name '*.episodes.csv' -o -name policy.pt -o -name metrics.csv | sort | xargs sha256sum); }
results "$tmp/eref" > "$tmp/eref.sums"
exp_kills=0
for ((i = 1; i <= exp_trials; i++)); do
  d="$tmp/e$i"
  for ((k = 0; ; k++)); do
    set +e
    if (( k < 6 )); then
      "${experiment[@]}" --out "$d" > "$d.log" 2>&1 &
      pid=$!
      sleep "$(python3 -c "import random; random.seed($RANDOM); print(random.uniform(0.05, $exp_s))")"
      kill -9 "$pid" 2> /dev/null
      wait "$pid"; rc=$?
    else
      "${experiment[@]}" --out "$d" > "$d.log" 2>&1; rc=$?
    fi
    set -e
    (( rc == 0 )) && break
    (( rc == 137 )) || { cat "$d.log"; fail "experiment exited $rc in $d"; }
    exp_kills=$((exp_kills + 1))
  done
  results "$d" | diff -q - "$tmp/eref.sums" > /dev/null || fail "experiment trial $i: results differ from the uninterrupted study's"
  rm -rf "$d"
  echo "experiment trial $i: $k kills, results identical" >&2
done
echo "experiment: $exp_trials trials, $exp_kills kills: every study ended with the uninterrupted study's results"

# ---- a full disk ----
mkdir -p "$tmp/full"
how="tmpfs"
if ! mount -t tmpfs -o size=$(( $(stat -c %s "$tmp/ref/checkpoint.pt") * 3 / 2 )) tmpfs "$tmp/full" 2> /dev/null; then
  how="file-size limit (no tmpfs mount here)"
fi
# The run up to its last good checkpoint is made elsewhere and copied in: writing the next checkpoint beside it
# then needs twice its size, which the disk does not have.
train --out "$tmp/pre" --stop-after 6 > /dev/null
cp -r "$tmp/pre" "$tmp/full/run"
cp "$tmp/full/run/checkpoint.pt" "$tmp/good.pt"
set +e
if [[ $how == tmpfs ]]; then
  train --out "$tmp/full/run" --resume > /dev/null 2> "$tmp/err"; rc=$?
else
  ( trap '' XFSZ; ulimit -f $(( $(stat -c %s "$tmp/good.pt") / 1024 - 2 ));
    exec "$bin" train --scenario "$sc" --algo brnn --config "$cfg" --episodes "$episodes" --seed 5 \
      --set checkpoint_every_episodes=3 --out "$tmp/full/run" --resume ) > /dev/null 2> "$tmp/err"; rc=$?
fi
set -e
[[ $rc -eq 2 ]] || { cat "$tmp/err"; fail "full disk ($how): exit $rc, not 2"; }
[[ $(grep -c . "$tmp/err") -eq 1 ]] || { cat "$tmp/err"; fail "full disk: the error is not one line"; }
grep -q "write failed (.*); the previous file is unchanged" "$tmp/err" || { cat "$tmp/err"; fail "full disk: message"; }
cmp -s "$tmp/full/run/checkpoint.pt" "$tmp/good.pt" || fail "full disk: the last good checkpoint changed"
ls "$tmp/full/run" | grep -q '\.tmp\.' && fail "full disk: a temporary file was left"
echo "full disk ($how): $(cat "$tmp/err")"
mkdir -p "$tmp/roomy"; cp -r "$tmp/full/run" "$tmp/roomy/"
umount "$tmp/full" 2> /dev/null || true
train --out "$tmp/roomy/run" --resume > /dev/null
cmp -s "$tmp/roomy/run/policy.pt" "$tmp/ref/policy.pt" || fail "full disk: the run resumed elsewhere differs from the reference"
echo "full disk: the last good checkpoint resumed elsewhere to the uninterrupted result"
echo "crash_test: ok"
