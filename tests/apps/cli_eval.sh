#!/usr/bin/env bash
# eval: JSON fields present; same seed => identical JSON apart from timing, whatever the thread count;
# other seed => different; --record + plot trajectory produce a PNG.
set -eu
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sc="$src/scenarios/3v1_fan.yaml"
"$bin" eval --scenario "$sc" --episodes 64 --seed 5 --threads 1 --out "$tmp/a.json" > /dev/null
"$bin" eval --scenario "$sc" --episodes 64 --seed 5 --threads 2 --out "$tmp/b.json" > /dev/null
"$bin" eval --scenario "$sc" --episodes 64 --seed 6 --threads 2 --out "$tmp/c.json" > /dev/null
strip() { python3 -c "import json,sys; j=json.load(open(sys.argv[1])); j.pop('timing'); print(json.dumps(j, sort_keys=True))" "$1"; }
for k in scenario policy episodes seed success_rate success_rate_ci95 mean_capture_time_s capture_time_ci95 \
         collisions_per_episode timeouts numerical_failures; do
  grep -q "\"$k\"" "$tmp/a.json" || { echo "FAIL: JSON lacks $k"; exit 1; }
done
[[ "$(strip "$tmp/a.json")" == "$(strip "$tmp/b.json")" ]] || { echo "FAIL: same seed, different JSON"; diff <(strip "$tmp/a.json") <(strip "$tmp/b.json"); exit 1; }
[[ "$(strip "$tmp/a.json")" != "$(strip "$tmp/c.json")" ]] || { echo "FAIL: other seed gave identical JSON"; exit 1; }
# A learned policy too: one compute thread per eval worker, so units give the same bits on any thread.
pol="$src/models/3v1_fan/brnn/policy.pt"
if [[ -f "$pol" ]] && ! "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then
  "$bin" eval --scenario "$sc" --policy "$pol" --episodes 256 --seed 5 --threads 1 --out "$tmp/p1.json" > /dev/null 2>&1
  "$bin" eval --scenario "$sc" --policy "$pol" --episodes 256 --seed 5 --threads 2 --out "$tmp/p2.json" > /dev/null 2>&1
  [[ "$(strip "$tmp/p1.json")" == "$(strip "$tmp/p2.json")" ]] || { echo "FAIL: learned policy, different JSON across threads"; exit 1; }
fi
python3 - "$tmp/a.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
assert 0 <= j["success_rate"] <= 1, j
lo, hi = j["success_rate_ci95"]; assert lo <= j["success_rate"] <= hi, j
assert j["episodes"] == 64 and j["seed"] == 5
PY
"$bin" eval --scenario "$src/scenarios/5v2.yaml" --episodes 2 --seed 1 --record "$tmp/t.csv" --record-episodes 1 > /dev/null
head -1 "$tmp/t.csv" | grep -q '^episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status$'
grep -q ',PUAV5,' "$tmp/t.csv" && grep -q ',EUAV2,' "$tmp/t.csv"
if command -v gnuplot > /dev/null; then
  "$bin" plot trajectory --input "$tmp/t.csv" --out "$tmp/t.png" > /dev/null
  [[ $(stat -c %s "$tmp/t.png") -gt 10000 ]] || { echo "FAIL: trajectory PNG too small"; exit 1; }
fi
"$bin" --help | grep -q eval
"$bin" eval --help | grep -q -- --record-episodes
echo "cli_eval: ok"
