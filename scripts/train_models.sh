#!/usr/bin/env bash
# Trains the shipped policies (models/<scenario>/<algo>/) and records a manifest for each:
# command, config, seed, source revision, training wall time, evaluation figures (1000 fresh episodes).
# Usage: scripts/train_models.sh [episodes_3v1] [episodes_5v2] [seed]      (defaults: the paper's budgets)
# Runs two trainings at a time (one core each).
set -euo pipefail
cd "$(dirname "$0")/.."
ep3=${1:-30000}; ep5=${2:-50000}; seed=${3:-1}
bin=build/uavpursuit
rev=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain 2>/dev/null | grep -q . && echo "+dirty" || true)
work=$(mktemp -d)
train_one() {  # scenario algo episodes
  local sc=$1 algo=$2 ep=$3 out="$work/$1_$2"
  local cmd="$bin train --scenario scenarios/$sc.yaml --algo $algo --config configs/$algo.yaml --episodes $ep --seed $seed --out $out --threads 1"
  local t0; t0=$(date +%s)
  $cmd > "$work/${sc}_${algo}.log" 2>&1
  local wall=$(( $(date +%s) - t0 ))
  local dst="models/$sc/$algo"
  mkdir -p "$dst"
  cp "$out/policy.pt" "$out/config.yaml" "$dst/"
  cp "$out/metrics.csv" "$dst/metrics.csv"
  $bin eval --scenario "scenarios/$sc.yaml" --policy "$dst/policy.pt" --episodes 1000 --seed 999 --out "$dst/eval.json" > /dev/null
  cat > "$dst/manifest.json" <<JSON
{
  "scenario": "$sc",
  "algo": "$algo",
  "episodes": $ep,
  "seed": $seed,
  "command": "$cmd",
  "config": "models/$sc/$algo/config.yaml",
  "source_revision": "$rev$dirty",
  "training_wall_time_s": $wall,
  "machine": "$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')",
  "evaluation": $(cat "$dst/eval.json" | sed 's/^/  /' | sed '1s/^  //')
}
JSON
  echo "trained $dst in ${wall}s"
}
pids=()
for job in "3v1_fan brnn $ep3" "3v1_fan maddpg $ep3" "3v1_triangle brnn $ep3" "3v1_triangle maddpg $ep3" \
           "5v2 brnn $ep5" "5v2 maddpg $ep5"; do
  train_one $job &
  pids+=($!)
  if (( ${#pids[@]} == 2 )); then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
done
wait
rm -rf "$work"
