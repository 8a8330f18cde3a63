#!/usr/bin/env bash
# eval: JSON fields present; same seed => identical JSON apart from timing, whatever the thread count;
# other seed => different; --record + plot trajectory produce a PNG; --episodes-csv and `compare` of two such
# files (paired counts, exact McNemar, other starts refused); scripts/intercept_bound.py and
# scripts/capture_sequence.py on hand-checked tracks.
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
# The lead-pursuit reference policy by name.
"$bin" eval --scenario "$sc" --policy intercept --episodes 16 --seed 5 --threads 1 --out "$tmp/i.json" > /dev/null
grep -q '"policy": "intercept"' "$tmp/i.json" || { echo "FAIL: --policy intercept"; exit 1; }
"$bin" eval --scenario "$src/scenarios/5v2.yaml" --episodes 2 --seed 1 --record "$tmp/t.csv" --record-episodes 1 > /dev/null
head -1 "$tmp/t.csv" | grep -q '^episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status,gamma_deg,psi_deg,bank_deg,target_dist_m,threat,links,scenario$'
grep -q ',PUAV5,' "$tmp/t.csv" && grep -q ',EUAV2,' "$tmp/t.csv"
if command -v gnuplot > /dev/null; then
  "$bin" plot trajectory --input "$tmp/t.csv" --out "$tmp/t.png" > /dev/null
  [[ $(stat -c %s "$tmp/t.png") -gt 10000 ]] || { echo "FAIL: trajectory PNG too small"; exit 1; }
fi
# --episodes-csv: one row per episode, the same starts for every method (the seed column), success and capture
# time agreeing with the JSON summary.
"$bin" eval --scenario "$sc" --episodes 40 --seed 5 --threads 2 --out "$tmp/e1.json" --episodes-csv "$tmp/e1.csv" > /dev/null
"$bin" eval --scenario "$sc" --policy intercept --episodes 40 --seed 5 --threads 1 --episodes-csv "$tmp/e2.csv" > /dev/null
python3 - "$tmp/e1.json" "$tmp/e1.csv" "$tmp/e2.csv" <<'PY'
import csv, json, sys
j = json.load(open(sys.argv[1]))
a = list(csv.DictReader(open(sys.argv[2]))); b = list(csv.DictReader(open(sys.argv[3])))
assert len(a) == 40 and len(b) == 40, (len(a), len(b))
assert [r["episode"] for r in a] == [str(i) for i in range(40)]
assert [r["seed"] for r in a] == [r["seed"] for r in b], "the same --seed must give the same starts"
wins = [float(r["capture_time_s"]) for r in a if r["success"] == "1"]
assert len(wins) == j["successes"], (len(wins), j["successes"])
assert abs(sum(wins) / len(wins) - j["mean_capture_time_s"]) < 1e-6
PY
# compare: the two files paired episode by episode; its counts recomputed here from the files.
"$bin" compare "$tmp/e1.csv" "$tmp/e2.csv" --out "$tmp/cmp.json" > "$tmp/cmp.txt"
grep -q "exact McNemar p" "$tmp/cmp.txt" || { echo "FAIL: compare printed no McNemar line"; cat "$tmp/cmp.txt"; exit 1; }
python3 - "$tmp/e1.csv" "$tmp/e2.csv" "$tmp/cmp.json" <<'PY'
import csv, json, math, sys
a = [int(r["success"]) for r in csv.DictReader(open(sys.argv[1]))]
b = [int(r["success"]) for r in csv.DictReader(open(sys.argv[2]))]
j = json.load(open(sys.argv[3]))
only_a = sum(x and not y for x, y in zip(a, b)); only_b = sum(y and not x for x, y in zip(a, b))
assert (j["episodes"], j["a"]["successes"], j["b"]["successes"]) == (40, sum(a), sum(b)), j
assert (j["only_a"], j["only_b"], j["both_fail"]) == (only_a, only_b, sum(not x and not y for x, y in zip(a, b))), j
n = only_a + only_b
p = 1.0 if n == 0 else min(1.0, 2 * sum(math.comb(n, k) for k in range(min(only_a, only_b) + 1)) / 2 ** n)
assert abs(j["mcnemar_exact_p"] - p) < 1e-12, (j["mcnemar_exact_p"], p)
assert only_a + only_b >= 1, "the test needs discordant episodes (the heuristic captures ~75 %, intercept ~100 %)"
ta = [float(r["capture_time_s"]) for r in csv.DictReader(open(sys.argv[1]))]
tb = [float(r["capture_time_s"]) for r in csv.DictReader(open(sys.argv[2]))]
d = [x - y for x, y, s, u in zip(ta, tb, a, b) if s and u]
ct = j["capture_time_difference_s"]
assert ct["pairs"] == len(d) >= 2 and abs(ct["mean"] - sum(d) / len(d)) < 1e-9, (ct, len(d))
assert ct["ci95"][0] < ct["mean"] < ct["ci95"][1] and 0 <= ct["paired_t_p"] <= 1, ct
PY
# A file changed after it was written is detected (its SHA-256 beside it), not compared.
[[ -f "$tmp/e2.csv.sha256.json" ]] || { echo "FAIL: eval --episodes-csv wrote no checksum"; exit 1; }
echo >> "$tmp/e2.csv"   # an empty line: the parser skips it, the checksum does not
set +e
"$bin" compare "$tmp/e1.csv" "$tmp/e2.csv" > /dev/null 2> "$tmp/err.txt"; rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "e2.csv: corrupted evaluation" "$tmp/err.txt" || { echo "FAIL: corrupted file compared ($rc)"; cat "$tmp/err.txt"; exit 1; }
# Files from other starts are refused: one line naming the file, exit 2, no JSON written.
"$bin" eval --scenario "$sc" --policy intercept --episodes 40 --seed 6 --threads 1 --episodes-csv "$tmp/e3.csv" > /dev/null
set +e
"$bin" compare "$tmp/e1.csv" "$tmp/e3.csv" --out "$tmp/bad.json" > /dev/null 2> "$tmp/err.txt"; rc=$?
set -e
[[ $rc -eq 2 ]] || { echo "FAIL: compare of other starts exited $rc"; exit 1; }
grep -q "e3.csv: episode row 1 .*not the same initial conditions" "$tmp/err.txt" || { echo "FAIL: compare error"; cat "$tmp/err.txt"; exit 1; }
[[ $(wc -l < "$tmp/err.txt") -eq 1 && ! -e "$tmp/bad.json" ]] || { echo "FAIL: compare error not one line, or JSON written"; exit 1; }
# ... and so are the same seeds on another scenario: every episode's start fingerprint (the `start` column)
# differs.
"$bin" eval --scenario "$src/scenarios/3v1_triangle.yaml" --policy intercept --episodes 40 --seed 5 --threads 1 --episodes-csv "$tmp/e4.csv" > /dev/null
python3 -c "import json,sys; assert json.load(open(sys.argv[1]))['scenario'] == '3v1_triangle'" "$tmp/e4.csv.sha256.json" \
  || { echo "FAIL: the checksum file does not name the scenario"; exit 1; }
expect_refused() {  # FILE PATTERN: compare e1.csv FILE exits 2 with one line matching PATTERN
  set +e
  "$bin" compare "$tmp/e1.csv" "$1" > /dev/null 2> "$tmp/err.txt"; local rc=$?
  set -e
  [[ $rc -eq 2 && $(wc -l < "$tmp/err.txt") -eq 1 ]] && grep -q "$2" "$tmp/err.txt" \
    || { echo "FAIL: compare e1.csv $1 ($rc)"; cat "$tmp/err.txt"; exit 1; }
}
expect_refused "$tmp/e4.csv" "e4.csv: episode 0 starts from another initial condition than in .*e1.csv"
# A scenario file edited under the same name (the evaders' start moved 1 m) is refused: the name alone would
# have paired it. A renamed copy whose evaders fly another model starts from the same places and pairs.
sed 's/center_m: \[0, 0, 1500\]/center_m: [1, 0, 1500]/' "$sc" > "$tmp/fan_moved.yaml"
grep -q "center_m: \[1, 0, 1500\]" "$tmp/fan_moved.yaml" || { echo "FAIL: test scenario not edited"; exit 1; }
"$bin" eval --scenario "$tmp/fan_moved.yaml" --policy intercept --episodes 40 --seed 5 --threads 1 --episodes-csv "$tmp/e5.csv" > /dev/null
expect_refused "$tmp/e5.csv" "e5.csv: episode 0 starts from another initial condition"
sed -e 's/^name: 3v1_fan/name: fan_gap_seeking/' -e 's/^evader_policy:/evader_policy:\n  model: gap_seeking/' "$sc" > "$tmp/fan_gap.yaml"
grep -q "^  model: gap_seeking" "$tmp/fan_gap.yaml" || { echo "FAIL: test scenario not edited"; exit 1; }
"$bin" eval --scenario "$tmp/fan_gap.yaml" --policy intercept --episodes 40 --seed 5 --threads 1 --episodes-csv "$tmp/e6.csv" > /dev/null
"$bin" compare "$tmp/e1.csv" "$tmp/e6.csv" > "$tmp/cmp6.txt" || { echo "FAIL: the same starts with another evader model not paired"; exit 1; }
grep -q "every episode's start fingerprint agrees" "$tmp/cmp6.txt" && grep -q "note: A ran on scenario 3v1_fan, B on fan_gap_seeking" "$tmp/cmp6.txt" \
  || { echo "FAIL: compare output"; cat "$tmp/cmp6.txt"; exit 1; }
# Files from before the fingerprints (no `start` column; the scenario's name in the checksum file) pair by
# start seed and by the scenario names their checksum files record.
python3 - "$tmp/e4.csv" "$tmp/e4old.csv" "$tmp/e2.csv" "$tmp/e2old.csv" <<'PY'
import hashlib, json, sys
for src, dst in ((sys.argv[1], sys.argv[2]), (sys.argv[3], sys.argv[4])):
    lines = open(src).read().splitlines()
    assert lines[0].endswith(",start"), lines[0]
    text = "".join(l.rsplit(",", 1)[0] + "\n" for l in lines)
    open(dst, "w").write(text)
    meta = json.load(open(src + ".sha256.json"))
    meta.pop("checksum")  # the JSON's own checksum (common/json_file.h): a file without one is read as is
    meta["episodes_csv_sha256"] = hashlib.sha256(text.encode()).hexdigest()
    open(dst + ".sha256.json", "w").write(json.dumps(meta))
PY
"$bin" compare "$tmp/e1.csv" "$tmp/e2old.csv" > "$tmp/cmp7.txt" || { echo "FAIL: a file from before the fingerprints not paired"; exit 1; }
grep -q "the same start seeds; a file without start fingerprints" "$tmp/cmp7.txt" || { echo "FAIL: compare output"; cat "$tmp/cmp7.txt"; exit 1; }
set +e
"$bin" compare "$tmp/e2old.csv" "$tmp/e4old.csv" > /dev/null 2> "$tmp/err.txt"; rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "e4old.csv: evaluated on scenario 3v1_triangle, .*e2old.csv on 3v1_fan" "$tmp/err.txt" \
  || { echo "FAIL: compare of two scenarios' older files ($rc)"; cat "$tmp/err.txt"; exit 1; }
"$bin" --help | grep -q eval
"$bin" eval --help | grep -q -- --record-episodes
# Intercept bound (scripts/intercept_bound.py), a hand-checked case: a pursuer at 100 m/s flies straight at a
# parked evader 1000 m away, so capture (60 m) and the bound are both at 9.4 s, i.e. the 9.5 s sample. The same
# track recorded with a starting speed of 50 m/s is faster than the model allows: the script must refuse it.
synth() { python3 - "$1" "$2" <<'PY'
import sys
out, v0 = sys.argv[1], float(sys.argv[2])
with open(out, "w") as f:
    f.write("episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status\n")
    for k in range(39):
        t = 0.25 * k
        st = "captured" if k == 38 else "active"
        f.write(f"0,{t},PUAV1,pursuer,{100.0 * t},0,1000,{v0 if k == 0 else 100.0},active\n")
        f.write(f"0,{t},EUAV1,evader,1000,0,1000,0,{st}\n")
PY
}
synth "$tmp/b1.csv" 100; synth "$tmp/b2.csv" 50
python3 "$src/scripts/intercept_bound.py" straight="$tmp/b1.csv" > "$tmp/bound.txt"
grep -Eq '^straight +100.0 +9.50 +9.50 +1.000' "$tmp/bound.txt" || { echo "FAIL: intercept bound"; cat "$tmp/bound.txt"; exit 1; }
if python3 "$src/scripts/intercept_bound.py" straight="$tmp/b2.csv" > /dev/null 2>&1; then
  echo "FAIL: intercept_bound accepted a capture before its bound"; exit 1
fi
# Capture sequence (scripts/capture_sequence.py), a hand-checked case: two evaders, three pursuers; at t = 0 two
# pursuers are nearer evader B (200 m and 900 m away from it) than A; A is caught at 10 s, B at 16 s: gap 6 s,
# 2 pursuers nearer the other evader 5 s before the first capture, the nearest 200 m from it.
python3 - "$tmp/seq.csv" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    f.write("episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status\n")
    for k in range(17):
        t = float(k)
        f.write(f"0,{t},EUAV1,evader,0,0,1000,0,{'captured' if k >= 10 else 'active'}\n")
        f.write(f"0,{t},EUAV2,evader,5000,0,1000,0,{'captured' if k >= 16 else 'active'}\n")
        for u, x in (("PUAV1", 100), ("PUAV2", 4800), ("PUAV3", 4100)):
            f.write(f"0,{t},{u},pursuer,{x},0,1000,0,active\n")
PY
python3 "$src/scripts/capture_sequence.py" two="$tmp/seq.csv" > "$tmp/seq.txt"
grep -Eq '^two +1 +10.0 +16.0 +6.0 +2.00 +200$' "$tmp/seq.txt" || { echo "FAIL: capture sequence"; cat "$tmp/seq.txt"; exit 1; }
if python3 "$src/scripts/capture_sequence.py" bad="$tmp/a.json" > /dev/null 2>&1; then
  echo "FAIL: capture_sequence accepted a file that is not a trajectory CSV"; exit 1
fi
# Input paths relative to the checkout work from any directory, as in demo and the experiment configs.
(cd "$tmp" && "$bin" eval --scenario scenarios/3v1_fan.yaml --policy intercept --episodes 2 --out rel.json > /dev/null) \
  || { echo "FAIL: eval --scenario scenarios/3v1_fan.yaml from another directory"; exit 1; }
grep -q '"scenario": "3v1_fan"' "$tmp/rel.json" || { echo "FAIL: the checkout's scenario was not the one evaluated"; exit 1; }
echo "cli_eval: ok"
