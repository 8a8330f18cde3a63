#!/usr/bin/env bash
# robustness: a tiny grid (two rules, 12 episodes, two axes; loss 0 and range inf are one channel) writes the CSV, JSON and report; a rerun reuses
# every cell with the same output; bad configs and flags exit 2 with one line naming the file, key and rule.
set -u
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
cat > "$tmp/r.yaml" <<YAML
scenarios: [{name: 3v1_fan, file: $src/scenarios/3v1_fan.yaml}]
methods: [{name: heuristic, policy: heuristic}, {name: pn, policy: pn}]
eval: {episodes: 12, seed: 5}
grid: {loss: [0, 0.5], range_m: [.inf, 500]}
YAML
"$bin" robustness --config "$tmp/r.yaml" --out "$tmp/out" --threads 2 > "$tmp/o1" 2> "$tmp/e1" || { echo "FAIL: run exited $?"; cat "$tmp/e1"; exit 1; }
head -1 "$tmp/out/robustness.csv" | grep -q '^scenario,method,axis,value,comms,episodes,successes,success_rate,success_lo95,success_hi95,capture_time_mean_s' \
  || { echo "FAIL: csv header"; fail=1; }
[[ $(wc -l < "$tmp/out/robustness.csv") -eq 11 ]] || { echo "FAIL: want 10 rows"; cat "$tmp/out/robustness.csv"; fail=1; }
grep -q '^3v1_fan,pn,range_m,500,' "$tmp/out/robustness.csv" || { echo "FAIL: pn range_m 500 row"; fail=1; }
grep -q 'cell 10/10' "$tmp/e1" || { echo "FAIL: progress lines"; cat "$tmp/e1"; fail=1; }
grep -q 'ETA' "$tmp/e1" || { echo "FAIL: no ETA"; fail=1; }
grep -q 'range_m=inf .*(same inputs as an earlier cell)' "$tmp/e1" || { echo "FAIL: loss 0 = range inf not shared"; fail=1; }
for f in robustness.json report.md cells/3v1_fan/pn/loss_0.json; do
  [[ -s "$tmp/out/$f" ]] || { echo "FAIL: missing $f"; fail=1; }
done
grep -q 'Fisher' "$tmp/out/report.md" || { echo "FAIL: report lacks the tests"; fail=1; }
if command -v gnuplot > /dev/null; then
  [[ -s "$tmp/out/figures/3v1_fan_loss.png" ]] || { echo "FAIL: no figure"; fail=1; }
fi
cp "$tmp/out/robustness.csv" "$tmp/first.csv"
"$bin" robustness --config "$tmp/r.yaml" --out "$tmp/out" --threads 1 --no-figures > "$tmp/o2" 2> "$tmp/e2"
grep -q 'cells: 0 evaluated, 10 reused' "$tmp/o2" || { echo "FAIL: rerun evaluated cells"; cat "$tmp/o2"; fail=1; }
cmp -s "$tmp/first.csv" "$tmp/out/robustness.csv" || { echo "FAIL: rerun changed the csv"; fail=1; }
# A learned evader's weights replaced under the same scenario file: its cells are evaluated again.
mkdir -p "$tmp/le"
sed 's|weights: .*|weights: ev.json|' "$src/scenarios/evaders/3v1_fan_learned.yaml" > "$tmp/le/sc.yaml"
cp "$src/models/evaders/3v1_fan_vs_intercept/evader.json" "$tmp/le/ev.json"
printf 'scenarios: [{name: 3v1_fan_learned, file: %s}]\nmethods: [{name: pn, policy: pn}]\neval: {episodes: 2, seed: 5}\ngrid: {loss: [0.5]}\n' \
  "$tmp/le/sc.yaml" > "$tmp/le.yaml"
"$bin" robustness --config "$tmp/le.yaml" --out "$tmp/le_out" --no-figures > /dev/null 2>&1 || { echo "FAIL: learned-evader grid"; fail=1; }
cp "$src/models/evaders/hard_3v1_fan_vs_voronoi/evader.json" "$tmp/le/ev.json"
"$bin" robustness --config "$tmp/le.yaml" --out "$tmp/le_out" --no-figures > "$tmp/o3" 2>&1
grep -q 'cells: 2 evaluated, 0 reused' "$tmp/o3" || { echo "FAIL: cells reused after the evader's weights changed"; cat "$tmp/o3"; fail=1; }

expect2() {  # expect2 "<description>" "<substring of message>" cmd...
  local desc=$1 want=$2; shift 2
  "$@" >"$tmp/out.txt" 2>"$tmp/err"; local rc=$?
  local msg; msg=$(grep -v '^$' "$tmp/err" | tail -1)
  local lines; lines=$(grep -vc '^$' "$tmp/err")
  if [[ $rc -ne 2 ]]; then echo "FAIL [$desc]: exit $rc, want 2 ($msg)"; fail=1; return; fi
  if [[ "$msg" != *"$want"* ]]; then echo "FAIL [$desc]: message '$msg' lacks '$want'"; fail=1; return; fi
  if [[ $lines -ne 1 ]]; then echo "FAIL [$desc]: $lines lines on stderr"; cat "$tmp/err"; fail=1; return; fi
  echo "ok   [$desc]: $msg"
}
sed 's/^eval:/evall:/' "$tmp/r.yaml" > "$tmp/unknown.yaml"
expect2 "unknown key" "unknown.yaml: evall: unknown key" "$bin" robustness --config "$tmp/unknown.yaml" --out "$tmp/x"
sed 's/loss: \[0, 0.5\]/loss: [0.5, 1.2]/' "$tmp/r.yaml" > "$tmp/prob.yaml"
expect2 "bad probability" "prob.yaml: grid.loss[1] = 1.2: must be a probability in [0, 1]" "$bin" robustness --config "$tmp/prob.yaml" --out "$tmp/x"
sed 's/policy: pn}/policy: nope.pt}/' "$tmp/r.yaml" > "$tmp/pol.yaml"
expect2 "missing policy" "methods[1].policy = nope.pt: neither a registered rule" "$bin" robustness --config "$tmp/pol.yaml" --out "$tmp/x"
expect2 "missing config" "nope.yaml: cannot open" "$bin" robustness --config "$tmp/nope.yaml" --out "$tmp/x"
sed 's/policy: pn}/policy: "pn:nav_constant=nan"}/' "$tmp/r.yaml" > "$tmp/polnan.yaml"
expect2 "rule with a bad parameter" "nav_constant" "$bin" robustness --config "$tmp/polnan.yaml" --out "$tmp/x"
grep -q "neither a registered rule" "$tmp/err" && { echo "FAIL [rule with a bad parameter]: called not a rule"; fail=1; }
expect2 "bad --threads" "--threads: must be a whole number in [0, 1024]" "$bin" robustness --config "$tmp/r.yaml" --out "$tmp/x" --threads -1
exit $fail
