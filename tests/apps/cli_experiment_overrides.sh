#!/usr/bin/env bash
# experiment --set / --seeds and extends: without training (--report-partial): the resolved config saved in the
# directory reflects them, a rerun with other seeds is refused, and bad entries exit 2 naming the entry.
set -u
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
if "$bin" experiment --config /nonexistent.yaml --out /nonexistent 2>&1 | grep -q "no LibTorch"; then echo "skip: no LibTorch"; exit 0; fi
"$bin" experiment --help | grep -q -- "--set methods.brnn.overrides.replay_capacity" || fail "--help lacks a --set example"
cat > "$tmp/base.yaml" <<YAML
title: base study
scenarios:
  - {name: 3v1_triangle, file: $src/scenarios/3v1_triangle.yaml, episodes: 12}
methods:
  - {name: brnn, algo: brnn, config: $src/configs/brnn.yaml, overrides: {num_envs: 4}}
  - {name: heuristic, algo: heuristic}
seeds: [1, 2]
eval: {episodes: 4, seed: 5}
YAML
printf 'extends: base.yaml\ntitle: child\nmethods:\n  - {name: brnn, overrides: {batch_size: 32}}\n' > "$tmp/child.yaml"
run() { "$bin" experiment --config "$tmp/child.yaml" --report-partial --no-figures "$@" > "$tmp/out.log" 2> "$tmp/err"; }
# No training: the resolved config is written, with the extends merge and the command line's changes.
run --out "$tmp/a" --seeds 3 --set eval.episodes=6 --set methods.brnn.overrides.replay_capacity=5000 \
  || { cat "$tmp/err"; fail "experiment --report-partial with --set/--seeds"; }
res="$tmp/a/experiment.resolved.yaml"
grep -q "^seeds: \[3\]$" "$res" && grep -q "episodes: 6," "$res" && grep -q "replay_capacity: 5000$" "$res" &&
  grep -q "batch_size: 32$" "$res" && grep -q "num_envs: 4$" "$res" || fail "resolved config lacks a change: $(cat "$res")"
# The same changes again: accepted; other seeds: refused as a different configuration.
run --out "$tmp/a" --seeds 3 --set eval.episodes=6 --set methods.brnn.overrides.replay_capacity=5000 || fail "same rerun"
run --out "$tmp/a" --seeds 1,2 --set eval.episodes=6 --set methods.brnn.overrides.replay_capacity=5000; rc=$?
[[ $rc -eq 2 ]] && grep -q "different experiment configuration" "$tmp/err" || fail "other --seeds not refused (rc $rc)"
# --comms is part of the resolved configuration: recorded per scenario, a rerun without it (or with another) refused.
run --out "$tmp/c" --comms "loss: 0.2" || { cat "$tmp/err"; fail "experiment --comms"; }
grep -q "comms: {loss: 0.2, latency_s: \[0, 0\]" "$tmp/c/experiment.resolved.yaml" || fail "resolved lacks comms: $(cat "$tmp/c/experiment.resolved.yaml")"
run --out "$tmp/c" --comms "loss: 0.2" || fail "same --comms rerun"
run --out "$tmp/c"; rc=$?
[[ $rc -eq 2 ]] && grep -q "different experiment configuration" "$tmp/err" || fail "rerun without --comms not refused (rc $rc)"
run --out "$tmp/c" --comms "loss: 0.3"; rc=$?
[[ $rc -eq 2 ]] && grep -q "different experiment configuration" "$tmp/err" || fail "other --comms not refused (rc $rc)"
run --out "$tmp/a" --seeds 3 --set eval.episodes=6 --set methods.brnn.overrides.replay_capacity=5000 --comms perfect \
  || fail "--comms perfect (the scenario's own channel) refused on a directory run without --comms"
# Bad entries: exit 2, one line naming the entry and the rule (the rest of the rules: experiment_extends_test).
bad() {  # description expected-substring args...
  local what=$1 want=$2; shift 2
  run --out "$tmp/bad" "$@"; local rc=$?
  [[ $rc -eq 2 ]] && [[ $(grep -c . "$tmp/err") -eq 1 ]] && grep -qF -- "$want" "$tmp/err" ||
    fail "$what: rc $rc, $(cat "$tmp/err")"
  echo "ok   [$what]: $(grep . "$tmp/err")"
}
bad "unknown key" "--set evl.episodes=3: evl: unknown key" --set evl.episodes=3
bad "unknown method" "--set methods.ppo.overrides.lr_actor=1: methods has no entry named 'ppo'" \
  --set methods.ppo.overrides.lr_actor=1
bad "bad --seeds" "--seeds 1,x: must be a comma-separated list" --seeds 1,x
bad "bad --comms" "--comms: comms.loss = 1.5: must be in [0, 1]" --comms "loss: 1.5"
# A bad key in the base is named in the base; a cycle names the files.
sed -i 's/seed: 5/seed: -5/' "$tmp/base.yaml"
bad "bad key in the base" "base.yaml: eval.seed = -5"
printf 'extends: child.yaml\n' >> "$tmp/base.yaml"
bad "extends cycle" "extends cycle"
echo "cli_experiment_overrides: ok"
