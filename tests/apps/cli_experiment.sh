#!/usr/bin/env bash
# experiment/report/demo end to end on a tiny budget: every report section, restart skips finished runs,
# an interrupted experiment resumes to the same result, common evaluation initial conditions, bad configs.
set -u
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$bin" train --help > /dev/null 2>&1 || fail "train --help"
if "$bin" experiment --config /nonexistent.yaml --out /nonexistent 2>&1 | grep -q "no LibTorch"; then echo "skip: no LibTorch"; exit 0; fi
small='num_envs: 4, learning_starts: 64, batch_size: 32, checkpoint_every_episodes: 4'
cat > "$tmp/exp.yaml" <<YAML
title: tiny study
scenarios:
  - {name: 3v1_triangle, file: $src/scenarios/3v1_triangle.yaml, episodes: 12}
methods:
  - {name: brnn, algo: brnn, config: $src/configs/brnn.yaml, overrides: {$small}}
  - {name: maddpg, algo: maddpg, config: $src/configs/maddpg.yaml,
     overrides: {$small, validation: {every_episodes: 6, episodes: 4, scenario: $src/scenarios/3v1_fan.yaml}}}
  - {name: ppo, algo: mappo, config: $src/configs/mappo.yaml,
     overrides: {num_envs: 4, checkpoint_every_episodes: 4, ppo: {rollout_steps: 32}}}
  - {name: heuristic, algo: heuristic}
  - {name: lead, algo: intercept}
seeds: [1, 2]
eval: {episodes: 24, seed: 5}
parallel_runs: 2
YAML
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/a" > "$tmp/a.log" 2>&1 || { cat "$tmp/a.log"; fail "experiment"; }
r="$tmp/a/report.md"
for want in "## 3v1_triangle" "| brnn | 2 |" "| maddpg | 2 |" "| heuristic | 1 |" "Significance" "Fisher p" "McNemar p (paired)" \
            "Mann-Whitney p" "capture Welch p (seeds)" "paired Δ s" "_curves.png" "brnn trajectory" "heuristic trajectory" "paper %" \
            "Policy selection" "| maddpg | 2 | 2 |" "Training runs" "| brnn | 1 | 12 |" "| lead | 1 |" "lead trajectory"; do
  grep -qF "$want" "$r" || fail "report lacks '$want'"
done
grep -qF "maddpg validates on \`$src/scenarios/3v1_fan.yaml\`" "$r" || fail "report does not say where maddpg validated"
grep -qF "brnn validates on" "$r" && fail "report says brnn validated elsewhere"
grep -qF "3v1_triangle_learner.png" "$r" || fail "report lacks the on-policy learner's statistics figure"
for f in figures/3v1_triangle_curves.png figures/3v1_triangle_brnn_trajectory.png figures/3v1_triangle_learner.png; do
  [[ -s "$tmp/a/$f" ]] || fail "missing $f"
done
# Same evaluation initial conditions for every method and seed (the per-episode seed column).
base=$(cut -d, -f1,2 "$tmp/a/eval/3v1_triangle/heuristic/seed0.episodes.csv" | md5sum)
for m in brnn/seed1 brnn/seed2 maddpg/seed1 lead/seed0; do
  [[ "$(cut -d, -f1,2 "$tmp/a/eval/3v1_triangle/$m.episodes.csv" | md5sum)" == "$base" ]] || fail "$m evaluated on other initial conditions"
done
# The paired McNemar cell of the reference (brnn) against lead: its counts from the episode files, each of
# brnn's seeds against lead's one evaluation of the same starts.
python3 - "$tmp/a/eval/3v1_triangle" "$r" <<'PY' || fail "McNemar cell"
import csv, re, sys
d, report = sys.argv[1], open(sys.argv[2]).read()
ok = lambda f: [r["success"] == "1" for r in csv.DictReader(open(f"{d}/{f}.episodes.csv"))]
lead = ok("lead/seed0")
only_ref = only_lead = 0
for s in ("brnn/seed1", "brnn/seed2"):
    for x, y in zip(ok(s), lead):
        only_ref += x and not y
        only_lead += y and not x
rows = [l for l in report.splitlines() if l.startswith("| lead |") and len(l.split("|")) == 13]
assert len(rows) == 1, rows
cell = rows[0].split("|")[4].strip()
want = f"({only_ref} / {only_lead})" if only_ref + only_lead else "n/a (0 / 0)"
assert cell.endswith(want), (cell, want)
PY
# The checksum beside an episodes file names the scenario it ran on (compare refuses other scenarios' files).
python3 -c "import json,sys; assert json.load(open(sys.argv[1]))['scenario'] == '3v1_triangle'" \
  "$tmp/a/eval/3v1_triangle/lead/seed0.episodes.csv.sha256.json" || fail "checksum file without the scenario"
"$bin" compare "$tmp/a/eval/3v1_triangle/brnn/seed1.episodes.csv" "$tmp/a/eval/3v1_triangle/lead/seed0.episodes.csv" \
  > /dev/null || fail "compare of two methods of the study"
# Every run records the binary that trained it (done.json and the report).
rev=$("$bin" --version | awk '{print $2}')
[[ -n "$rev" ]] && grep -qF "\"$rev\"" "$tmp/a/runs/3v1_triangle/brnn/seed1/done.json" || fail "done.json lacks revision $rev"
grep -qF "| $rev |" "$r" || fail "report lacks the training revision $rev"
# Shipping a run: the manifest records the revision from done.json and is valid JSON.
BIN="$bin" MODELS_DIR="$tmp/models" EVAL_EPISODES=8 ALGO=brnn SCENARIO=3v1_triangle bash "$src/scripts/ship_models.sh" "$tmp/a" 1 > /dev/null 2> "$tmp/ship.err" \
  || { cat "$tmp/ship.err"; fail "ship_models.sh"; }
python3 -c "import json,sys; m=json.load(open(sys.argv[1])); assert m['source_revision']==sys.argv[2] and m['evaluation']['episodes']==8, m" \
  "$tmp/models/3v1_triangle/brnn/manifest.json" "$rev" || fail "manifest lacks the run's revision"
[[ ! -d "$tmp/models/3v1_triangle/maddpg" ]] || fail "ALGO=brnn shipped maddpg too"
BIN="$bin" MODELS_DIR="$tmp/models_fan" SCENARIO=3v1_fan bash "$src/scripts/ship_models.sh" "$tmp/a" 1 > /dev/null 2>&1
[[ ! -d "$tmp/models_fan" ]] || fail "SCENARIO=3v1_fan shipped another scenario's runs"
# Restart: finished runs are skipped and nothing changes.
sum_before=$(cat "$tmp"/a/runs/*/*/*/metrics.csv | md5sum)
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/a" --parallel-runs 1 > "$tmp/a2.log" 2>&1 || fail "rerun"
[[ "$(cat "$tmp"/a/runs/*/*/*/metrics.csv | md5sum)" == "$sum_before" ]] || fail "rerun changed finished runs"
"$bin" report "$tmp/a" > /dev/null || fail "report DIR"
# A damaged study.json or done.json: exit 2 naming the file, and the existing report is kept.
cp -r "$tmp/a" "$tmp/damaged"
cp "$tmp/damaged/report.md" "$tmp/report.before"
# An edited evaluation (one number changed) is refused against the SHA-256 recorded beside it.
ep="$tmp/damaged/eval/3v1_triangle/heuristic/seed0.episodes.csv"
[[ -f "$ep.sha256.json" ]] || fail "no checksum beside $ep"
cp "$ep" "$tmp/ep.keep"
sed -i '2s/$/1/' "$ep"  # its team reward, one digit longer
cmp -s "$ep" "$tmp/ep.keep" && fail "the edit did not change $ep"
"$bin" report "$tmp/damaged" > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && grep -q "seed0.episodes.csv: corrupted evaluation" "$tmp/err" || fail "edited episodes.csv: rc $rc, $(cat "$tmp/err")"
cmp -s "$tmp/damaged/report.md" "$tmp/report.before" || fail "a refused report overwrote report.md"
cp "$tmp/ep.keep" "$ep"
echo '{"episodes": 12, "revisions": [7]}' > "$tmp/damaged/runs/3v1_triangle/brnn/seed1/done.json"
"$bin" report "$tmp/damaged" > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && grep -q "seed1/done.json: unexpected field type" "$tmp/err" || fail "bad done.json: rc $rc, $(cat "$tmp/err")"
cmp -s "$tmp/damaged/report.md" "$tmp/report.before" || fail "a refused report overwrote report.md"
echo '{"scenarios": [' > "$tmp/damaged/study.json"
"$bin" report "$tmp/damaged" > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && grep -q "study.json: not valid JSON" "$tmp/err" || fail "bad study.json: rc $rc, $(cat "$tmp/err")"
rm -f "$tmp/damaged/study.json"
"$bin" report "$tmp/damaged" > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && grep -q "not an experiment directory" "$tmp/err" || fail "no study.json: rc $rc, $(cat "$tmp/err")"
# Interrupted, then resumed: the same training results as the uninterrupted experiment.
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/b" --stop-after 4 > /dev/null 2>&1
[[ -f "$tmp/b/report.md" ]] && fail "interrupted experiment wrote a report"
# (resumed one run at a time: the parallelism is not part of the results)
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/b" --parallel-runs 1 > /dev/null 2>&1 || fail "resume"
[[ "$(cat "$tmp"/b/runs/*/*/*/metrics.csv | md5sum)" == "$sum_before" ]] || fail "resumed runs differ from uninterrupted ones"
grep -q "^$rev resumed$" "$tmp/b/runs/3v1_triangle/brnn/seed1/revisions.txt" || fail "resume not recorded in revisions.txt"
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/b" --parallel-runs 65 > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && grep -q -- "--parallel-runs 65: must be in" "$tmp/err" || fail "--parallel-runs 65 not refused (rc $rc)"
# A different config into the same directory is refused, and nothing is lost.
sed 's/seed: 5/seed: 6/' "$tmp/exp.yaml" > "$tmp/exp2.yaml"
"$bin" experiment --config "$tmp/exp2.yaml" --out "$tmp/a" > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && grep -q "different experiment configuration" "$tmp/err" || fail "different config not refused (rc $rc)"
[[ "$(cat "$tmp"/a/runs/*/*/*/metrics.csv | md5sum)" == "$sum_before" ]] || fail "refused run touched the directory"
# Bad experiment configs: exit 2 with the entry named.
bad() {  # description sed-expression expected-substring
  sed -e "$2" "$tmp/exp.yaml" > "$tmp/bad.yaml"
  "$bin" experiment --config "$tmp/bad.yaml" --out "$tmp/bad_out" > /dev/null 2> "$tmp/err"; local rc=$?
  [[ $rc -eq 2 ]] && grep -q "$3" "$tmp/err" || fail "$1: rc $rc, $(tail -1 "$tmp/err")"
  echo "ok   [$1]: $(tail -1 "$tmp/err")"
}
bad "unknown algorithm" 's/algo: maddpg/algo: ppo/' "methods\[1\].algo = ppo: unknown method (registered: heuristic, intercept, pn, encircle, voronoi, maddpg, brnn, mappo, mappo_brnn)"
bad "unknown scenario" 's|scenarios/3v1_triangle.yaml|scenarios/nope.yaml|' "unknown scenario"
bad "non-positive budget" 's/episodes: 12/episodes: 0/' "budget must be >= 1"
bad "unknown override key" 's/num_envs: 4/num_envz: 4/' "num_envz"
# The demo on a reduced episode count.
"$bin" demo --episodes 16 --out "$tmp/demo" > "$tmp/demo.log" 2>&1 || { cat "$tmp/demo.log"; fail "demo"; }
grep -q "## 5v2" "$tmp/demo/report.md" && grep -q "^| intercept |" "$tmp/demo/report.md" || fail "demo report incomplete"
echo "cli_experiment: ok"
