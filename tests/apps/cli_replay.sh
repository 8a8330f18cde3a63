#!/usr/bin/env bash
# `uavpursuit replay`: bad input is one line and exit 2 (missing file, not an episode recording, a recording of
# the first version, mixed scenarios, another initial condition, a missing episode, a label count); a good
# replay is written from another working directory, self-contained, with both runs and their events.
set -u
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
expect2() {  # expect2 "<description>" "<substring of message>" cmd...
  local desc=$1 want=$2; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  local msg; msg=$(grep -v '^$' "$tmp/err" | tail -1)
  if [[ $rc -ne 2 ]]; then echo "FAIL [$desc]: exit $rc, want 2 ($msg)"; fail=1; return; fi
  if [[ "$msg" != *"$want"* ]]; then echo "FAIL [$desc]: message '$msg' lacks '$want'"; fail=1; return; fi
  if [[ $(grep -vc '^$' "$tmp/err") -ne 1 ]]; then echo "FAIL [$desc]: more than one line"; fail=1; return; fi
  echo "ok   [$desc]: $msg"
}
rec() {  # rec SCENARIO POLICY SEED OUT
  "$bin" eval --scenario "$src/scenarios/$1.yaml" --policy "$2" --episodes 1 --seed "$3" --threads 1 \
      --record "$4" --record-episodes 1 > /dev/null || { echo "FAIL: eval $1 $2"; exit 1; }
}
rec 3v1_fan heuristic 3 "$tmp/h.csv"
rec 3v1_fan intercept 3 "$tmp/i.csv"
rec 3v1_fan heuristic 4 "$tmp/h4.csv"
rec 3v1_triangle heuristic 3 "$tmp/tri.csv"
printf 'episode,reward,success\n0,1,1\n' > "$tmp/metrics.csv"
printf 'episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status\n0,0,PUAV1,pursuer,0,0,1500,60,active\n' > "$tmp/v1.csv"
o="$tmp/r.html"
# A shipped scenario outside scenarios/ and scenarios/teams/ is found by its name: line.
rec hard/5v2 voronoi 3 "$tmp/hard.csv"
(cd "$tmp" && "$bin" replay --input hard.csv --out hard.html > "$tmp/out" 2>&1) && grep -q "hard_5v2" "$tmp/out" \
  || { echo "FAIL: replay of a scenarios/hard/ recording without --scenario: $(cat "$tmp/out")"; fail=1; }
expect2 "missing file" "nope.csv: no such file" "$bin" replay --input "$tmp/nope.csv" --out "$o"
expect2 "not an episode recording" "metrics.csv:1: header must be exactly" "$bin" replay --input "$tmp/metrics.csv" --out "$o"
expect2 "first-version recording" "v1.csv:1: a trajectory CSV of an older uavpursuit" "$bin" replay --input "$tmp/v1.csv" --out "$o"
expect2 "mixed scenarios" "tri.csv:2: scenario '3v1_triangle' differs" "$bin" replay --input "$tmp/h.csv" --input "$tmp/tri.csv" --out "$o"
expect2 "another initial condition" "does not start from the initial condition" "$bin" replay --input "$tmp/h.csv" --input "$tmp/h4.csv" --out "$o"
expect2 "missing episode" "episode 3 not found" "$bin" replay --input "$tmp/h.csv" --episode 3 --out "$o"
expect2 "label count" "--label: give one label per --input" "$bin" replay --input "$tmp/h.csv" --label a --label b --out "$o"
expect2 "scenario file of another scenario" "is not the scenario '3v1_fan'" "$bin" replay --input "$tmp/h.csv" --scenario "$src/scenarios/5v2.yaml" --out "$o"
sed '5s/,active,/,flying,/' "$tmp/h.csv" > "$tmp/bad_status.csv"
expect2 "bad status cell" "bad_status.csv:5: column status" "$bin" replay --input "$tmp/bad_status.csv" --out "$o"
[[ -f "$o" ]] && { echo "FAIL: a refused replay wrote $o"; fail=1; }
"$bin" replay --help | grep -q -- "--trail" || { echo "FAIL: --help lacks --trail"; fail=1; }

if [[ -f "$src/web/node_modules/.uavp/three-bundle.txt" ]]; then
  # From another working directory: the three.js bundle and the scenario are found through the binary's checkout.
  (cd "$tmp" && mkdir -p elsewhere && cd elsewhere && "$bin" replay --input ../h.csv --input ../i.csv --label heuristic \
      --label intercept --out ../sub/r.html) > "$tmp/out" || { echo "FAIL: replay"; exit 1; }
  grep -q "wrote ../sub/r.html (3v1_fan, 2 runs, 8 UAVs" "$tmp/out" || { echo "FAIL: summary line: $(cat "$tmp/out")"; fail=1; }
  f="$tmp/sub/r.html"
  size=$(stat -c %s "$f")
  [[ $size -lt 2000000 ]] || { echo "FAIL: replay is $size bytes"; fail=1; }
  for s in '"label":"heuristic"' '"label":"intercept"' '"type":"capture"' '"type":"collision"' 'three.js 0.' '__replay'; do
    grep -q -- "$s" "$f" || { echo "FAIL: replay lacks $s"; fail=1; }
  done
  echo "ok   [replay written: $size bytes]"
  # The demo writes one replay per scenario beside its figures and links it from report.md.
  "$bin" demo --episodes 2 --scenarios 3v1_fan --threads 1 --out "$tmp/demo" > /dev/null || { echo "FAIL: demo"; exit 1; }
  [[ -s "$tmp/demo/3v1_fan_replay.html" ]] || { echo "FAIL: demo wrote no replay"; fail=1; }
  grep -q '(3v1_fan_replay.html)' "$tmp/demo/report.md" || { echo "FAIL: report.md lacks the replay link"; fail=1; }
  grep -q '"label":"heuristic"' "$tmp/demo/3v1_fan_replay.html" || { echo "FAIL: demo replay lacks heuristic"; fail=1; }
else
  echo "skip [good replay]: web/node_modules not installed (scripts/setup.sh)"
fi
exit $fail
