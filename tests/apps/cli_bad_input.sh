#!/usr/bin/env bash
# CLI bad input: every case must print one error line naming the file/flag and exit with code 2.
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
  if grep -qi "segmentation\|terminate called\|abort" "$tmp/err"; then echo "FAIL [$desc]: crashed"; fail=1; return; fi
  echo "ok   [$desc]: $msg"
}
fan="$src/scenarios/3v1_fan.yaml"
mk() { sed -e "$1" "$fan" > "$tmp/$2"; echo "$tmp/$2"; }
expect2 "missing scenario file" "nope.yaml: cannot open" "$bin" eval --scenario "$tmp/nope.yaml" --episodes 2
printf 'name: [unclosed\n' > "$tmp/malformed.yaml"
expect2 "malformed YAML" "malformed YAML" "$bin" eval --scenario "$tmp/malformed.yaml" --episodes 2
expect2 "unknown key" "pursuer_type.max_speed_mpss: unknown key" "$bin" eval --scenario "$(mk 's/^  max_speed_mps: 100/  max_speed_mpss: 100/' unknown.yaml)" --episodes 2
expect2 "wrong type" "rules.capture_radius_m = abc: must be a number" "$bin" eval --scenario "$(mk 's/capture_radius_m: [0-9.]*/capture_radius_m: abc/' type.yaml)" --episodes 2
expect2 "negative speed" "min_speed_mps = -3: must be a finite number > 0" "$bin" eval --scenario "$(mk '0,/min_speed_mps: 35/s//min_speed_mps: -3/' neg.yaml)" --episodes 2
expect2 "min > max speed" "must be > min_speed_mps" "$bin" eval --scenario "$(mk '0,/min_speed_mps: 35/s//min_speed_mps: 120/' minmax.yaml)" --episodes 2
expect2 "zero pursuers" "teams.pursuers = 0: must be in [1, 16]" "$bin" eval --scenario "$(mk 's/pursuers: 3/pursuers: 0/' zero.yaml)" --episodes 2
expect2 "dt >= decision interval" "decision_interval_s = 0.05: must be > dt_s" "$bin" eval --scenario "$(mk 's/decision_interval_s: 0.25/decision_interval_s: 0.05/' dt.yaml)" --episodes 2
expect2 "bad enum" "must be one of {keep, flee, break}" "$bin" eval --scenario "$(mk 's/heading: keep/heading: sideways/' enum.yaml)" --episodes 2
expect2 "range min > max" "min must be <= max" "$bin" eval --scenario "$(mk 's/distance_m: \[[0-9]*, [0-9]*\]/distance_m: [3000, 2000]/' range.yaml)" --episodes 2
expect2 "unknown evader model" "evader_policy.model = clever: must be one of {threat_table, gap_seeking, learned}" "$bin" eval --scenario "$(mk 's/^evader_policy:/evader_policy:\n  model: clever/' model.yaml)" --episodes 2
expect2 "learned evader without weights" "evader_policy.model = learned: needs evader_policy.weights" "$bin" eval --scenario "$(mk 's/^evader_policy:/evader_policy:\n  model: learned/' learned.yaml)" --episodes 2
expect2 "learned evader, missing file" "evader_policy.weights" "$bin" eval --scenario "$(mk 's/^evader_policy:/evader_policy:\n  model: learned\n  weights: nope.json/' learned2.yaml)" --episodes 2
expect2 "team sizes the scenario cannot place" "randomize.pursuers = [2, 9]: each team size must be an integer in [1, teams.pursuers = 3]" "$bin" eval --scenario "$(mk '$ a randomize: {pursuers: [2, 9]}' teams.yaml)" --episodes 2
expect2 "eval --evader missing file" "--evader nope.json" "$bin" eval --scenario "$fan" --episodes 2 --evader nope.json
expect2 "train-evader elites" "--elites: must be in [1, population - 1]" "$bin" train-evader --scenario "$fan" --out "$tmp/ev" --population 4 --elites 4
expect2 "train-evader unknown pursuers" "--pursuers" "$bin" train-evader --scenario "$fan" --out "$tmp/ev2" --pursuers nobody
expect2 "comms probability in a scenario" "comms.loss = 1.5: must be in [0, 1]" "$bin" eval --scenario "$(mk '$ a comms: {loss: 1.5}' comms.yaml)" --episodes 2
expect2 "bad --episodes" "--episodes 0: must be in [1, 10000000]" "$bin" eval --scenario "$fan" --episodes 0
expect2 "unknown flag" "" "$bin" eval --scenario "$fan" --bogus
expect2 "missing policy file" "nope.pt" "$bin" eval --scenario "$fan" --policy "$tmp/nope.pt" --episodes 2
expect2 "unknown method" "--policy ppo: neither a registered rule (heuristic, intercept, pn, encircle, voronoi)" "$bin" eval --scenario "$fan" --policy ppo --episodes 2
expect2 "rule parameter out of range" "--policy pn:nav_constant=0: nav_constant = 0: must be a number in (0, 10]" "$bin" eval --scenario "$fan" --policy pn:nav_constant=0 --episodes 2
expect2 "unknown rule parameter" "unknown parameter gain (pn takes nav_constant, variant)" "$bin" eval --scenario "$fan" --policy pn:gain=2 --episodes 2
expect2 "--comms bad probability" "--comms: comms.loss = 2: must be in [0, 1]" "$bin" eval --scenario "$fan" --episodes 2 --comms "loss: 2"
expect2 "--comms unknown key" "--comms: comms.los: unknown key" "$bin" eval --scenario "$fan" --episodes 2 --comms "los: 0.2"
expect2 "--comms malformed" "--comms" "$bin" eval --scenario "$fan" --episodes 2 --comms "loss: [0.2"
expect2 "--comms negative latency" "comms.latency_s = -1: must be >= 0" "$bin" eval --scenario "$fan" --episodes 2 --comms "latency_s: -1"
expect2 "repeated key" "key 'name' given twice" "$bin" eval --scenario "$(mk '0,/^name:/s//name: twice\nname:/' twice.yaml)" --episodes 2
expect2 "second YAML document" "more than one YAML document" "$bin" eval --scenario "$(mk '$ a ---\nname: other' docs.yaml)" --episodes 2
printf ',' > "$tmp/comma.yaml"
expect2 "a stray comma (yaml-cpp's LoadAll never ended)" "comma.yaml: the first YAML document is empty" "$bin" eval --scenario "$tmp/comma.yaml" --episodes 2
expect2 "evaders outside the arena" "center_m = 100000: x and y +- jitter must lie inside the arena" "$bin" eval --scenario "$(mk 's/center_m: \[0, 0, /center_m: [100000, 0, /' outside.yaml)" --episodes 2
expect2 "an arena beyond float precision" "arena.half_width_m = 1e+300: must be in [1, 1e+06]" "$bin" eval --scenario "$(mk 's/half_width_m: [0-9]*/half_width_m: 1e300/' huge.yaml)" --episodes 2
expect2 "a device as scenario" "/dev/zero: not a regular file" "$bin" eval --scenario /dev/zero --episodes 2
expect2 "a device as --out" "/dev/full: not a regular file" "$bin" eval --scenario "$fan" --episodes 2 --out /dev/full
[[ -c /dev/full ]] || { echo "FAIL: /dev/full was replaced"; fail=1; }
expect2 "--episodes-csv and --out the same file" "the same file as --out or --record" "$bin" eval --scenario "$fan" --episodes 2 --out "$tmp/same2" --episodes-csv "$tmp/same2"
expect2 "--out and --record the same file" "the same file as --out" "$bin" eval --scenario "$fan" --episodes 2 --out "$tmp/same" --record "$tmp/same"
expect2 "negative --seed" "--seed: must be a whole number >= 0" "$bin" eval --scenario "$fan" --episodes 2 --seed -1
expect2 "--seed beyond 64 bits" "--seed: must be at most 18446744073709551615" "$bin" eval --scenario "$fan" --episodes 2 --seed 99999999999999999999999
expect2 "bench --seconds inf" "--seconds: must be in (0, 86400]" "$bin" bench --sim-only --seconds inf
expect2 "demo --models missing" "--models $tmp/nomodels: no such directory" "$bin" demo --models "$tmp/nomodels" --out "$tmp/demo"
expect2 "train-evader --resume of nothing" "--resume given but there is no evader training here" "$bin" train-evader --scenario "$fan" --out "$tmp/ev3" --resume
expect2 "eval --comms empty" "--comms: must not be empty" "$bin" eval --scenario "$fan" --episodes 2 --comms ""
expect2 "eval --evader empty" "--evader: must not be empty" "$bin" eval --scenario "$fan" --episodes 2 --evader ""
expect2 "experiment --seeds empty" "--seeds: must not be empty" "$bin" experiment --config "$src/configs/quick.yaml" --out "$tmp/exp0" --seeds ""
expect2 "plot learner --stats of empty names" "--stats = ',,': an empty statistic name" "$bin" plot learner --input "$tmp" --stats ",," --out "$tmp/x.png"
expect2 "bench --only unknown section" "--only sims: must be one of sim, inference" "$bin" bench --only sim,sims
"$bin" --version | grep -Eq '^uavpursuit ([0-9a-f]{12}(-dirty)?|unknown)$' || { echo "FAIL [--version]: $("$bin" --version)"; fail=1; }
echo garbage > "$tmp/bad.csv"
expect2 "bad trajectory csv" "bad.csv:1" "$bin" plot trajectory --input "$tmp/bad.csv" --out "$tmp/x.png"
if ! "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then
  t="$tmp/train"
  expect2 "train --set unknown key" "bogus: unknown key" "$bin" train --scenario "$fan" --episodes 1 --out "$t" --set bogus=1
  expect2 "train --set bad value" "lr_actor = 5: must be in (0, 1]" "$bin" train --scenario "$fan" --episodes 1 --out "$t" --set lr_actor=5
  expect2 "train --set without =" "expected KEY=VALUE" "$bin" train --scenario "$fan" --episodes 1 --out "$t" --set steps_per_update
  expect2 "policy for another evader count" "policy.pt: num_evaders" "$bin" eval --scenario "$fan" --policy "$src/models/5v2/brnn/policy.pt" --episodes 2
  expect2 "maddpg on another team size" "policy.pt: num_pursuers" "$bin" eval --scenario "$src/scenarios/teams/4v1_fan.yaml" --policy "$src/models/3v1_fan/maddpg/policy.pt" --episodes 2
  expect2 "learned method without a file" "--policy brnn: 'brnn' is a learned method" "$bin" eval --scenario "$fan" --policy brnn --episodes 2
  expect2 "train --algo of a rule" "--algo = heuristic: must be a learned method (maddpg, brnn, mappo, mappo_brnn)" "$bin" train --scenario "$fan" --algo heuristic --episodes 1 --out "$t"
  expect2 "train --comms bad value" "--comms: comms.burst.loss_bad = 3: must be in [0, 1]" "$bin" train --scenario "$fan" --episodes 1 --out "$t" --comms "burst: {loss_bad: 3}"
  expect2 "experiment --comms bad value" "--comms: comms.range_m = -5: must be >= 0" "$bin" experiment --config "$src/configs/quick.yaml" --out "$tmp/exp" --comms "range_m: -5"
  expect2 "train --until-success nan" "--until-success nan: must be in (0, 1]" "$bin" train --scenario "$fan" --episodes 1 --out "$t" --until-success nan
  expect2 "train --stop-after -1" "--stop-after: Value -1 not in range" "$bin" train --scenario "$fan" --episodes 1 --out "$t" --stop-after -1
  # A corrupted policy file given to an experiment is an error (exit 2), not a method "refused".
  cp "$src/models/3v1_fan/brnn/policy.pt" "$tmp/flip.pt"
  printf '\xff\xff\xff\xff' | dd of="$tmp/flip.pt" bs=1 seek=5000 conv=notrunc 2>/dev/null
  printf 'scenarios:\n  - {name: f, file: %s, episodes: 1}\nmethods:\n  - {name: h, algo: heuristic}\n  - {name: p, policy: %s}\nseeds: [1]\neval: {episodes: 2}\n' "$fan" "$tmp/flip.pt" > "$tmp/flip.yaml"
  expect2 "experiment with a corrupted policy file" "flip.pt: corrupted" "$bin" experiment --config "$tmp/flip.yaml" --out "$tmp/flipexp" --no-figures
  expect2 "train --set into a scalar" "'huber' is not a map" "$bin" train --scenario "$fan" --episodes 1 --out "$t" --set huber.x=1
fi
# Thread counts past any machine's (a thread each would exhaust memory before failing), for every command.
expect2 "eval --threads 10^9" "--threads: must be a whole number in [0, 1024]" "$bin" eval --scenario "$fan" --episodes 2 --threads 1000000000
expect2 "demo --threads -1" "--threads: must be a whole number in [0, 1024]" "$bin" demo --threads -1 --out "$tmp/demo"
expect2 "train-evader --threads 5000" "--threads: must be a whole number in [0, 1024]" "$bin" train-evader --scenario "$fan" --out "$tmp/ev3" --threads 5000
expect2 "not a command" "'bogus': not a command (commands: eval," "$bin" bogus
expect2 "empty --scenario" "--scenario: must not be empty" "$bin" eval --scenario "" --episodes 2
# An output over one of the command's inputs is refused, and the input stays as it was.
cp "$fan" "$tmp/in.yaml"
expect2 "eval --out over --scenario" "--out $tmp/in.yaml: the same file as --scenario" "$bin" eval --scenario "$tmp/in.yaml" --episodes 2 --out "$tmp/in.yaml"
expect2 "eval --record over --scenario" "the same file as --scenario" "$bin" eval --scenario "$tmp/in.yaml" --episodes 2 --record "$tmp/in.yaml"
cmp -s "$fan" "$tmp/in.yaml" || { echo "FAIL: eval overwrote its scenario"; fail=1; }
cp "$src/models/3v1_fan/brnn/policy.pt" "$tmp/p.pt"
if ! "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then
  expect2 "eval --out over --policy" "the same file as --policy" "$bin" eval --scenario "$fan" --policy "$tmp/p.pt" --episodes 2 --out "$tmp/p.pt"
  expect2 "eval --policy of a YAML file" "in.yaml: not a policy file (neither this program's checksum line" "$bin" eval --scenario "$fan" --policy "$tmp/in.yaml" --episodes 2
  head -c 300 "$tmp/p.pt" > "$tmp/cut.pt"
  expect2 "eval --policy of a truncated policy file" "cut.pt: corrupted policy file (no integrity footer" "$bin" eval --scenario "$fan" --policy "$tmp/cut.pt" --episodes 2
  cmp -s "$src/models/3v1_fan/brnn/policy.pt" "$tmp/p.pt" || { echo "FAIL: eval overwrote its policy file"; fail=1; }
fi
"$bin" eval --scenario "$fan" --episodes 4 --seed 3 --record "$tmp/r.csv" --episodes-csv "$tmp/e.csv" >/dev/null
cp "$tmp/e.csv" "$tmp/e.keep"
expect2 "compare --out over A" "--out $tmp/e.csv: the same file as A" "$bin" compare "$tmp/e.csv" "$tmp/e.csv" --out "$tmp/e.csv"
cmp -s "$tmp/e.csv" "$tmp/e.keep" || { echo "FAIL: compare overwrote its input"; fail=1; }
expect2 "replay --out over --input" "the same file as --input" "$bin" replay --input "$tmp/r.csv" --out "$tmp/r.csv"
expect2 "plot trajectory --out over --input" "--out $tmp/r.csv: must name a .png file" "$bin" plot trajectory --input "$tmp/r.csv" --out "$tmp/r.csv"
head -c 20 "$tmp/r.csv" | grep -q "^episode,t_s" || { echo "FAIL: replay or plot overwrote its input"; fail=1; }
expect2 "plot curves --window -1" "--window -1: must be >= 1 (episodes), or 0 (automatic)" "$bin" plot curves --input "$tmp/m.csv" --window -1 --out "$tmp/w.png"
if command -v gnuplot > /dev/null; then
  expect2 "plot to an unwritable path" "/proc/x.png: cannot write" "$bin" plot trajectory --input "$tmp/r.csv" --out /proc/x.png
fi
expect2 "compare a missing file" "nope.csv: cannot open" "$bin" compare "$tmp/nope.csv" "$tmp/e.csv"
[[ $(grep -c . "$tmp/err") -eq 1 ]] || { echo "FAIL: compare of a missing file printed more than one line"; cat "$tmp/err"; fail=1; }
# Rows are checked as the writer writes them (a hand-made file, its checksum recomputed beside it).
for row in "0,1,won,1,10,0,0,1," "0,1,timeout,1,10,0,0,1," "0,1,timeout,2,nan,0,0,1," "0,1,timeout,0,abc,0,0,1," \
           "0,1,timeout,0,nan,-3,0,1," "0,1,timeout,0,nan,0,0.5,1," "0,1,success,1,10x,0,0,1," "0,1,success,1,nan,0,0,1,"; do
  printf 'episode,seed,outcome,success,capture_time_s,collisions,crashes,team_reward,start\n%s0123456789abcdef\n' "$row" > "$tmp/u.csv"
  python3 -c "import hashlib,json,sys; p=sys.argv[1]; json.dump({'episodes_csv_sha256': hashlib.sha256(open(p,'rb').read()).hexdigest()}, open(p+'.sha256.json','w'))" "$tmp/u.csv"
  expect2 "episodes row $row" "u.csv:2: " "$bin" compare "$tmp/u.csv" "$tmp/u.csv"
done
# A directory command into another one's directory: refused before anything is written (both write report.md).
# (Each command as small as it gets, so a refusal that stops working fails fast instead of running a study.)
mkdir -p "$tmp/rob/cells"; printf 'x\n' > "$tmp/rob/report.md"
printf 'scenarios:\n  - {name: 3v1_fan, file: %s, episodes: 1}\nmethods:\n  - {name: heuristic, algo: heuristic}\nseeds: [1]\neval: {episodes: 2, seed: 1}\n' "$fan" > "$tmp/tiny_exp.yaml"
expect2 "experiment into a robustness directory" "--out $tmp/rob: holds a robustness study (cells); \`experiment\` would write its own files into that one's" "$bin" experiment --config "$tmp/tiny_exp.yaml" --out "$tmp/rob" --no-figures
expect2 "demo into a robustness directory" "--out $tmp/rob: holds a robustness study (cells)" "$bin" demo --out "$tmp/rob" --episodes 2 --scenarios 3v1_fan --no-figures
mkdir -p "$tmp/stu"; printf '{}\n' > "$tmp/stu/study.json"
expect2 "robustness into an experiment directory" "--out $tmp/stu: holds an experiment (study.json)" "$bin" robustness --config "$src/configs/robustness.yaml" --out "$tmp/stu" --episodes 1 --no-figures
expect2 "train-evader into an experiment directory" "--out $tmp/stu: holds an experiment (study.json)" "$bin" train-evader --scenario "$fan" --out "$tmp/stu" --generations 1 --population 2 --elites 1 --episodes 1
[[ "$(cat "$tmp/rob/report.md")" == x ]] || { echo "FAIL: a refused command wrote report.md"; fail=1; }
"$bin" demo --out "$tmp/dem" --episodes 2 --scenarios 3v1_fan --no-figures > /dev/null 2>&1 || { echo "FAIL: demo"; fail=1; }
expect2 "experiment into a demo directory" "--out $tmp/dem: holds a demo (demo.json)" "$bin" experiment --config "$tmp/tiny_exp.yaml" --out "$tmp/dem" --no-figures
mkdir -p "$tmp/dpar/study/cells"
expect2 "demo --train into a robustness directory" "--out $tmp/dpar/study: holds a robustness study (cells)" "$bin" demo --train --train-config "$tmp/tiny_exp.yaml" --out "$tmp/dpar"
# An evader training resumed on an edited scenario is refused; one refitted to a single elite resumes.
cp "$fan" "$tmp/ev_sc.yaml"
ev_flags=(--pursuers pn --generations 1 --population 2 --elites 1 --episodes 1 --validation-episodes 2 --out "$tmp/evt")
"$bin" train-evader --scenario "$tmp/ev_sc.yaml" "${ev_flags[@]}" > /dev/null 2>&1 || { echo "FAIL: tiny train-evader"; fail=1; }
"$bin" train-evader --scenario "$tmp/ev_sc.yaml" "${ev_flags[@]}" --resume > /dev/null 2> "$tmp/err" ||
  { echo "FAIL: resume of a one-elite evader training: $(cat "$tmp/err")"; fail=1; }
sed -i 's/capture_radius_m: 60/capture_radius_m: 61/' "$tmp/ev_sc.yaml"
expect2 "train-evader --resume on an edited scenario" "evt/state.json: the evader was trained on scenario 3v1_fan as it was then; $tmp/ev_sc.yaml has been edited since" \
  "$bin" train-evader --scenario "$tmp/ev_sc.yaml" "${ev_flags[@]}" --resume
# Against a pursuer policy file replaced since: refused too.
cp "$src/models/3v1_fan/brnn/policy.pt" "$tmp/pp.pt"
ev2=(--pursuers "$tmp/pp.pt" --generations 1 --population 2 --elites 1 --episodes 1 --validation-episodes 2 --out "$tmp/evp")
if ! "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then
  "$bin" train-evader --scenario "$fan" "${ev2[@]}" > /dev/null 2>&1 || { echo "FAIL: train-evader against a policy file"; fail=1; }
  cp "$src/models/3v1_fan/maddpg/policy.pt" "$tmp/pp.pt"
  expect2 "train-evader --resume against a replaced policy file" "evp/state.json: the evader was trained against other pursuers" \
    "$bin" train-evader --scenario "$fan" "${ev2[@]}" --resume
fi
# Bytes that are not UTF-8, and newlines, in words of the command line: escaped, one line.
expect2 "a command word with a byte that is not UTF-8" "'ev\\xffal': not a command" "$bin" $'ev\xffal'
expect2 "an option value with a newline" "\\n" "$bin" eval --scenario "$fan" --episodes $'1\n2'
[[ $(grep -c . "$tmp/err") -eq 1 ]] || { echo "FAIL: a newline in an option value split the message"; cat "$tmp/err"; fail=1; }
expect2 "plot bogus" "'bogus': not a command of plot (commands: trajectory, curves, learner" "$bin" plot bogus
expect2 "an option before the command" "'--bogus': not an option of uavpursuit" "$bin" --bogus
expect2 "eval --episodes 10^9" "--episodes 1000000000: must be in [1, 10000000]" "$bin" eval --scenario "$fan" --episodes 1000000000
expect2 "--record-episodes without --record" "--record-episodes: needs --record" "$bin" eval --scenario "$fan" --episodes 2 --record-episodes 3
expect2 "plot --out not a PNG" "--out $tmp/x.pt: must name a .png file" "$bin" plot curves --input "$tmp/m.csv" --out "$tmp/x.pt"
expect2 "demo scenario name with a path" "--scenarios ../x: must be a non-empty UTF-8 name" "$bin" demo --scenarios ../x --out "$tmp/demo2"
mkdir -p "$tmp/d"; cp "$fan" "$tmp/d/config.yaml"
if ! "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then
  expect2 "train --out over its --scenario" "--out $tmp/d/config.yaml: the same file as --scenario" "$bin" train --scenario "$tmp/d/config.yaml" --episodes 1 --out "$tmp/d"
  cmp -s "$fan" "$tmp/d/config.yaml" || { echo "FAIL: train overwrote its scenario"; fail=1; }
  mkdir -p "$tmp/donerun"; printf '{}\n' > "$tmp/donerun/done.json"
  expect2 "train --resume of an experiment's finished run" "--out $tmp/donerun: holds a finished run of an experiment (done.json)" "$bin" train --scenario "$fan" --episodes 1 --out "$tmp/donerun" --resume
fi
cp "$fan" "$tmp/d/progress.csv"
expect2 "train-evader --out over its --scenario" "--out $tmp/d/progress.csv: the same file as --scenario" "$bin" train-evader --scenario "$tmp/d/progress.csv" --out "$tmp/d"
printf 'title: x\n' > "$tmp/d/report.md"
expect2 "experiment --config among its outputs" "--out $tmp/d/report.md: the same file as --config" "$bin" experiment --config "$tmp/d/report.md" --out "$tmp/d"
# The same starts from a scenario edited under its name (another capture radius): paired, with a note.
sed 's/capture_radius_m: 60/capture_radius_m: 80/' "$fan" > "$tmp/fan80.yaml"
"$bin" eval --scenario "$tmp/fan80.yaml" --episodes 4 --seed 3 --episodes-csv "$tmp/e80.csv" > /dev/null
"$bin" compare "$tmp/e.csv" "$tmp/e80.csv" > "$tmp/cmp80.txt" 2>&1 && grep -q "from two different files" "$tmp/cmp80.txt" \
  || { echo "FAIL: an edited scenario of the same name compared without a note"; cat "$tmp/cmp80.txt"; fail=1; }
# A file of this version (a start column) whose checksum file was removed is refused, not read unverified.
cp "$tmp/e.csv" "$tmp/nosum.csv"
expect2 "episodes file without its checksum" "nosum.csv: its checksum file" "$bin" compare "$tmp/nosum.csv" "$tmp/e.csv"
# Names become paths and CSV columns: a scenario (or threat level) name that cannot is refused.
expect2 "scenario name with a slash" "name: must not hold '/'" "$bin" eval --scenario "$(mk 's#^name: 3v1_fan#name: ../../etc/x#' slash.yaml)" --episodes 2
expect2 "scenario name not UTF-8" "name: must be UTF-8 text" "$bin" eval --scenario "$(mk 's/^name: 3v1_fan/name: "3v1_\xff"/' utf8.yaml)" --episodes 2 --out "$tmp/u.json"
expect2 "two threat levels of one name" "name = critical: another level has this name" "$bin" eval --scenario "$(mk 's/{name: high,/{name: critical,/' dup.yaml)" --episodes 2
expect2 "scenario without a name" "name: required key is missing" "$bin" eval --scenario "$(mk '/^name: /d' noname.yaml)" --episodes 2
# Outputs of one eval are written together: an output that cannot be written leaves the others as they were.
"$bin" eval --scenario "$fan" --episodes 2 --seed 4 --out "$tmp/keep2.json" > /dev/null  # an earlier run's summary
cp "$tmp/keep2.json" "$tmp/keep2.before"
expect2 "eval with an unwritable --episodes-csv" "cannot write" "$bin" eval --scenario "$fan" --episodes 3 --out "$tmp/keep2.json" --episodes-csv /proc/x.csv
cmp -s "$tmp/keep2.json" "$tmp/keep2.before" || { echo "FAIL: a failing eval replaced its other output"; fail=1; }
ls "$tmp" | grep -q "keep2.json.tmp" && { echo "FAIL: a temporary file was left"; fail=1; }
# An atomic write never leaves a partial file: a failing eval must not clobber an existing --out.
echo '{"keep": true}' > "$tmp/keep.json"
"$bin" eval --scenario "$tmp/nope.yaml" --out "$tmp/keep.json" >/dev/null 2>&1
grep -q keep "$tmp/keep.json" || { echo "FAIL: existing output was clobbered"; fail=1; }
# Outputs are checked before the work: a file of another kind is not replaced, a path that cannot be made fails
# at once, and a directory command does not replace a user's files of its names in a directory not its own.
"$bin" eval --scenario "$fan" --episodes 2 --seed 3 --episodes-csv "$tmp/kind.csv" > /dev/null
cp "$tmp/kind.csv" "$tmp/kind.before"
expect2 "eval --out over an episodes CSV" "--out $tmp/kind.csv: exists and is not an evaluation summary (eval's JSON)" "$bin" eval --scenario "$fan" --episodes 2 --out "$tmp/kind.csv"
expect2 "eval --record over an episodes CSV" "--record $tmp/kind.csv: exists and is not a trajectory CSV" "$bin" eval --scenario "$fan" --episodes 2 --record "$tmp/kind.csv"
cmp -s "$tmp/kind.csv" "$tmp/kind.before" || { echo "FAIL: a refused eval replaced a file of another kind"; fail=1; }
"$bin" eval --scenario "$fan" --episodes 2 --seed 3 --episodes-csv "$tmp/kind.csv" > /dev/null || { echo "FAIL: eval did not replace its own kind of file"; fail=1; }
# compare --out: only its own JSON is replaced (it replaced any file, a policy or an eval summary too).
"$bin" eval --scenario "$fan" --episodes 3 --seed 4 --policy pn --episodes-csv "$tmp/kind_b.csv" > /dev/null
"$bin" eval --scenario "$fan" --episodes 3 --seed 4 --episodes-csv "$tmp/kind_a.csv" > /dev/null
expect2 "compare --out over an episodes CSV" "--out $tmp/kind.before: exists and is not a comparison (compare's JSON)" "$bin" compare "$tmp/kind_a.csv" "$tmp/kind_b.csv" --out "$tmp/kind.before"
cmp -s "$tmp/kind.csv" "$tmp/kind.before" || { echo "FAIL: a refused compare replaced a file of another kind"; fail=1; }
"$bin" compare "$tmp/kind_a.csv" "$tmp/kind_b.csv" --out "$tmp/cmp/ab.json" > /dev/null &&
  "$bin" compare "$tmp/kind_a.csv" "$tmp/kind_b.csv" --out "$tmp/cmp/ab.json" > /dev/null ||
  { echo "FAIL: compare did not write (or replace) its own JSON in a new directory"; fail=1; }
# compare of a file with itself says so; a study inside a study is refused; a manifest listing no files too.
"$bin" compare "$tmp/kind_a.csv" "$tmp/kind_a.csv" | grep -q "note: A and B are the same file" ||
  { echo "FAIL: compare of a file with itself did not say so"; fail=1; }
printf 'scenarios: [{name: 3v1_fan, file: %s, episodes: 10}]\nmethods: [{name: heuristic, algo: heuristic}]\nseeds: [1]\neval: {episodes: 3, seed: 777}\n' "$fan" > "$tmp/tiny_study.yaml"
"$bin" experiment --config "$tmp/tiny_study.yaml" --out "$tmp/study" --no-figures > /dev/null ||
  { echo "FAIL: the tiny study did not run"; fail=1; }
grep -q "| heuristic | 1 | .* | 68.3 | " "$tmp/study/report.md" || { echo "FAIL: the paper's column is missing on the paper's fan"; fail=1; }
# An entry called 3v1_fan on the hard fan is not the paper's scenario: no paper column (it was matched by the name).
sed "s|file: $fan|file: $src/scenarios/hard/3v1_fan.yaml|" "$tmp/tiny_study.yaml" > "$tmp/tiny_hard.yaml"
"$bin" experiment --config "$tmp/tiny_hard.yaml" --out "$tmp/study_hard" --no-figures > /dev/null ||
  { echo "FAIL: the tiny hard study did not run"; fail=1; }
grep -q "| heuristic | 1 | .* | n/a | .* | n/a | " "$tmp/study_hard/report.md" ||
  { echo "FAIL: the paper's figures were put beside the hard fan"; grep heuristic "$tmp/study_hard/report.md"; fail=1; }
# A study missing a result says so at the top (and on stderr), not only in its cell.
rm "$tmp/study_hard/eval/3v1_fan/heuristic/"seed0.*
"$bin" report "$tmp/study_hard" --no-figures > /dev/null 2> "$tmp/partial.err"
grep -q "Incomplete: 1 of 1 method × scenario results are missing" "$tmp/study_hard/report.md" &&
  grep -q "1 of 1 results missing" "$tmp/partial.err" || { echo "FAIL: an incomplete report did not say so"; fail=1; }
expect2 "a study inside a study" "--out $tmp/study/runs: inside the study $tmp/study (its experiment.resolved.yaml)" "$bin" experiment --config "$tmp/tiny_study.yaml" --out "$tmp/study/runs" --no-figures
if "$bin" eval --scenario "$fan" --policy "$src/models/3v1_fan/brnn/policy.pt" --episodes 1 > /dev/null 2>&1; then  # LibTorch build
  mkdir -p "$tmp/mdl" && cp "$src/models/3v1_fan/brnn/policy.pt" "$tmp/mdl/" && echo '[]' > "$tmp/mdl/manifest.json"
  expect2 "a manifest that lists no files" "$tmp/mdl/manifest.json: files: must be a map of the model's files" "$bin" eval --scenario "$fan" --policy "$tmp/mdl/policy.pt" --episodes 2
fi
echo '{"study": 1}' > "$tmp/other.json"
expect2 "eval --out over another command's JSON" "--out $tmp/other.json: exists and is not an evaluation summary" "$bin" eval --scenario "$fan" --episodes 2 --out "$tmp/other.json"
expect2 "eval --out a directory" "--out $tmp: is a directory" "$bin" eval --scenario "$fan" --episodes 2 --out "$tmp"
expect2 "eval --record under a file" "cannot create its directory $tmp/kind.csv" "$bin" eval --scenario "$fan" --episodes 2000000 --record "$tmp/kind.csv/r.csv"
"$bin" eval --scenario "$fan" --episodes 2 --out "$tmp/new/dir/s.json" > /dev/null && [[ -f "$tmp/new/dir/s.json" ]] \
  || { echo "FAIL: eval --out did not create its directory"; fail=1; }
mkdir -p "$tmp/mine"; echo "my notes" > "$tmp/mine/report.md"
expect2 "demo over a user's report.md" "--out $tmp/mine: holds report.md but no demo.json (not a directory" "$bin" demo --out "$tmp/mine" --episodes 2
expect2 "robustness over a user's report.md" "holds report.md but no robustness.json (not a directory" "$bin" robustness --out "$tmp/mine"
grep -q "my notes" "$tmp/mine/report.md" || { echo "FAIL: a user's report.md was replaced"; fail=1; }
expect2 "demo --train with an evaluation flag" "--episodes: not used with --train" "$bin" demo --train --episodes 5 --out "$tmp/dt"
expect2 "replay --out not .html" "--out $tmp/r.png: must name a .html file" "$bin" replay --input "$tmp/nope.csv" --out "$tmp/r.png"
if ! "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then
  expect2 "a replay learner's --set on mappo" "--set tau=0.1: tau is a setting of the replay learners, not of mappo" "$bin" train --scenario "$fan" --algo mappo --episodes 1 --out "$tmp/m" --set tau=0.1
  expect2 "a misspelt --set key" "replay_capacty: unknown key (did you mean 'replay_capacity'?)" "$bin" train --scenario "$fan" --episodes 1 --out "$tmp/m" --set replay_capacty=10
  expect2 "experiment over a user's report.md" "holds report.md but no experiment.resolved.yaml (not a directory" "$bin" experiment --config "$src/configs/paper.yaml" --out "$tmp/mine"
fi
exit $fail
