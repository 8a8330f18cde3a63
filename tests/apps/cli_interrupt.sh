#!/usr/bin/env bash
# Ctrl-C (SIGINT) or SIGTERM during `train` and `experiment`: the run writes a checkpoint at the next episode
# boundary and exits 130 / 143, and the resumed run is the uninterrupted one bit for bit.
set -u
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
if "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then echo "core-only build: skipped"; exit 0; fi
sc="$src/scenarios/3v1_fan.yaml"
small=(--set num_envs=4 --set hidden=16 --set gru_hidden=8 --set batch_size=32 --set replay_capacity=3000
       --set learning_starts=64 --set checkpoint_every_episodes=100000 --set validation.every_episodes=0)
# Waits until FILE exists (the run is under way), then sends SIG; returns the exit code. The job runs with job
# control on (set -m), as from a terminal: a script's background job is started ignoring SIGINT otherwise.
interrupt() {  # sig file cmd...
  local sig=$1 file=$2; shift 2
  set -m
  "$@" > "$tmp/out" 2> "$tmp/err" &
  local pid=$! n=0
  set +m
  while [[ ! -e "$file" && $n -lt 600 ]]; do sleep 0.1; n=$((n + 1)); done
  sleep 0.5
  kill "-$sig" "$pid"
  wait "$pid"
}
# train: the first metrics.csv write (every 100 episodes) shows it is training; no periodic checkpoint.
interrupt INT "$tmp/r/metrics.csv" "$bin" train --scenario "$sc" --episodes 100000 --seed 2 --out "$tmp/r" "${small[@]}"
rc=$?
[[ $rc -eq 130 ]] || { cat "$tmp/out" "$tmp/err"; fail "train after SIGINT: exit $rc, expected 130"; }
grep -q "interrupted at [0-9]* of 100000 episodes: checkpoint written" "$tmp/out" || { cat "$tmp/out"; fail "no interrupted line"; }
grep -q "stopping at the next safe point" "$tmp/err" || { cat "$tmp/err"; fail "no notice on stderr"; }
[[ -f "$tmp/r/checkpoint.pt" ]] || fail "no checkpoint after SIGINT"
done_eps=$(($(wc -l < "$tmp/r/metrics.csv") - 1))
[[ $done_eps -ge 100 ]] || fail "metrics.csv has $done_eps episodes"
# Resumed to 40 episodes more, it is the run that was never interrupted.
n=$((done_eps + 40))
"$bin" train --scenario "$sc" --episodes $n --seed 2 --out "$tmp/r" --resume > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "resume"; }
"$bin" train --scenario "$sc" --episodes $n --seed 2 --out "$tmp/u" "${small[@]}" > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "uninterrupted"; }
cmp -s <(cut -d, -f1-7 "$tmp/r/metrics.csv") <(cut -d, -f1-7 "$tmp/u/metrics.csv") || fail "interrupted and resumed differs from uninterrupted"
cmp -s "$tmp/r/policy.pt" "$tmp/u/policy.pt" || fail "policy.pt differs from the uninterrupted run's"
# A background job of a script (no job control) is started with SIGINT ignored: it keeps running (Ctrl-C on
# the script is not for it), and SIGTERM still stops it at a checkpoint.
"$bin" train --scenario "$sc" --episodes 100000 --seed 2 --out "$tmp/bg" "${small[@]}" > "$tmp/out" 2> "$tmp/err" &
pid=$!; n=0
while [[ ! -e "$tmp/bg/metrics.csv" && $n -lt 600 ]]; do sleep 0.1; n=$((n + 1)); done
kill -INT "$pid"; sleep 1
kill -0 "$pid" 2> /dev/null || fail "a background job started ignoring SIGINT stopped on it"
kill -TERM "$pid"; wait "$pid"; rc=$?
[[ $rc -eq 143 && -f "$tmp/bg/checkpoint.pt" ]] || { cat "$tmp/err"; fail "SIGTERM after an ignored SIGINT: exit $rc"; }
# experiment: SIGTERM while its runs train; the same command then finishes them, to the uninterrupted result.
cat > "$tmp/exp.yaml" <<YAML
title: interrupted
scenarios:
  - {name: 3v1_fan, file: $sc, episodes: 300}
methods:
  - {name: brnn, algo: brnn, config: $src/configs/brnn.yaml,
     overrides: {num_envs: 4, steps_per_update: 8, hidden: 16, gru_hidden: 8, batch_size: 32, replay_capacity: 3000, learning_starts: 64,
                 checkpoint_every_episodes: 100000, validation: {every_episodes: 0}}}
seeds: [1, 2]
eval: {episodes: 8, seed: 5}
parallel_runs: 2
YAML
interrupt TERM "$tmp/e/runs/3v1_fan/brnn/seed1/metrics.csv" "$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/e" --no-figures
rc=$?
[[ $rc -eq 143 ]] || { cat "$tmp/out" "$tmp/err"; fail "experiment after SIGTERM: exit $rc, expected 143"; }
grep -q "interrupted: the running trainings wrote a checkpoint" "$tmp/err" || { cat "$tmp/err"; fail "no interrupted line"; }
[[ -f "$tmp/e/report.md" ]] && fail "an interrupted experiment wrote a report"
[[ -f "$tmp/e/runs/3v1_fan/brnn/seed1/checkpoint.pt" ]] || fail "no checkpoint in the interrupted study"
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/e" --no-figures > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "re-run"; }
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/f" --no-figures > "$tmp/out" 2>&1 || { cat "$tmp/out"; fail "uninterrupted study"; }
for s in 1 2; do
  d=runs/3v1_fan/brnn/seed$s
  cmp -s <(cut -d, -f1-7 "$tmp/e/$d/metrics.csv") <(cut -d, -f1-7 "$tmp/f/$d/metrics.csv") || fail "seed $s: resumed study run differs"
done
echo "ok"
