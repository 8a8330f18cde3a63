#!/usr/bin/env bash
# Copies the seed-<S> policies of an experiment directory into models/<scenario>/<algo>/ (what the demo
# evaluates), with their training log, resolved config and a manifest recording the command, config, seed,
# source revision, training wall time and a fresh evaluation (1000 episodes, seed 999).
# Usage: scripts/ship_models.sh EXPERIMENT_DIR [seed]     e.g. scripts/ship_models.sh out/quick 1
# The manifest's source revision is the one the run's done.json records (experiment runs record the binaries
# that trained them); TRAIN_REV=<commit> overrides it, and runs from before that record fall back to HEAD
# with a warning. NOTE="..." adds a
# free-text note to every manifest (e.g. how the wall time was measured); ALGO=<learner> (brnn, maddpg, mappo, mappo_brnn) ships only that
# learner's policies, SCENARIO=<name> only that scenario's. MODELS_DIR (default models), BIN (default
# build/uavpursuit) and EVAL_EPISODES (default
# 1000) are for tests.
set -euo pipefail
cd "$(dirname "$0")/.."
exp=${1:?usage: scripts/ship_models.sh EXPERIMENT_DIR [seed]}; seed=${2:-1}
bin=${BIN:-build/uavpursuit}
models=${MODELS_DIR:-models}
episodes_eval=${EVAL_EPISODES:-1000}
cmd=$(grep -o '"command": "[^"]*"' "$exp/study.json" | cut -d'"' -f4)
for run in "$exp"/runs/*/*/seed"$seed"; do
  [[ -f "$run/done.json" && -f "$run/policy.pt" ]] || { echo "skip $run (not finished)"; continue; }
  algo=$(basename "$(dirname "$run")"); sc=$(basename "$(dirname "$(dirname "$run")")")
  [[ -n "${ALGO:-}" && "$algo" != "$ALGO" ]] && continue
  [[ -n "${SCENARIO:-}" && "$sc" != "$SCENARIO" ]] && continue
  rev=${TRAIN_REV:-$(python3 -c 'import json, sys; print(" then ".join(json.load(open(sys.argv[1])).get("revisions", [])))' "$run/done.json")}
  if [[ -z "$rev" ]]; then
    rev=$(git rev-parse --short HEAD)
    echo "warning: $run/done.json records no revision; the manifest says HEAD ($rev) (set TRAIN_REV to correct it)" >&2
  fi
  dst="$models/$sc/$algo"; mkdir -p "$dst"
  cp "$run/policy.pt" "$run/config.yaml" "$run/metrics.csv" "$dst/"
  rm -f "$dst/manifest.json"  # its recorded SHA-256s are for the files replaced here
  rm -f "$dst/validation.csv"
  if [[ -f "$run/validation.csv" ]]; then cp "$run/validation.csv" "$dst/"; fi
  "$bin" eval --scenario "scenarios/$sc.yaml" --policy "$dst/policy.pt" --episodes "$episodes_eval" --seed 999 \
      --out "$dst/eval.json" > /dev/null
  wall=$(grep -o '"wall_s": [0-9.e+]*' "$run/done.json" | awk '{print $2}')
  episodes=$(grep -o '"episodes": [0-9]*' "$run/done.json" | awk '{print $2}')
  {
    echo "{"
    echo "  \"scenario\": \"$sc\", \"algo\": \"$algo\", \"seed\": $seed, \"episodes\": $episodes,"
    echo "  \"command\": \"$cmd\","
    echo "  \"run\": \"$run\","
    echo "  \"config\": \"$dst/config.yaml\","
    echo "  \"source_revision\": \"$rev\","
    echo "  \"training_wall_time_s\": $wall,"
    [[ -n "${NOTE:-}" ]] && echo "  \"note\": \"${NOTE//\"/\\\"}\","
    echo "  \"machine\": \"$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')\","
    echo "  \"evaluation_command\": \"$bin eval --scenario scenarios/$sc.yaml --policy $dst/policy.pt --episodes $episodes_eval --seed 999\","
    echo "  \"evaluation\": $(tr -d '\n' < "$dst/eval.json")"
    echo "}"
  } > "$dst/manifest.json"
  python3 scripts/record_checksums.py "$dst" > /dev/null  # each file's SHA-256 (eval/demo check policy.pt's)
  echo "shipped $dst ($(du -h "$dst/policy.pt" | cut -f1) policy)"
done
