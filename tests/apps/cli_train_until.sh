#!/usr/bin/env bash
# train --until-success: stops at the first validation that reaches the target, records target.json and
# wall_time.csv, and a resumed finished run trains nothing; plot curves against environment steps and wall
# time; bad values exit 2 with one line; an on-policy run's default --threads (2 on two cores) gives the
# bytes of --threads 1.
set -eu
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
if "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then echo "core-only build: skipped"; exit 0; fi
sc="$src/scenarios/3v1_fan.yaml"
# Lead pursuit flies the pursuers (residual actions on a near-zero actor): validation captures from the start.
small=(--set num_envs=2 --set hidden=16 --set gru_hidden=8 --set batch_size=32 --set replay_capacity=3000
       --set learning_starts=64 --set residual_on_intercept=true --set validation.every_episodes=4
       --set validation.episodes=8 --set checkpoint_every_episodes=100)
"$bin" train --scenario "$sc" --episodes 200 --seed 3 --out "$tmp/r" "${small[@]}" --until-success 0.5 > "$tmp/log" 2>&1 \
  || { cat "$tmp/log"; fail "train --until-success"; }
grep -q "stopped when good" "$tmp/log" || { cat "$tmp/log"; fail "no 'stopped when good' line"; }
for f in target.json wall_time.csv metrics.csv policy.pt checkpoint.pt; do [[ -f "$tmp/r/$f" ]] || fail "no $f"; done
python3 - "$tmp/r" <<'PY'
import json, sys
d = sys.argv[1]
t = json.load(open(d + "/target.json"))
rows = open(d + "/metrics.csv").read().splitlines()
assert rows[0].endswith(",env_steps"), rows[0]
assert len(rows) - 1 == t["episode"] < 200, (len(rows), t)
assert int(rows[-1].split(",")[6]) == t["env_steps"], (rows[-1], t)
walls = open(d + "/wall_time.csv").read().splitlines()
assert walls[0] == "episode,wall_s" and len(walls) - 1 == t["episode"], walls[:3]
assert t["until_success"] == 0.5 and t["validation_successes"] >= 4, t
PY
sum=$(md5sum < "$tmp/r/metrics.csv")
"$bin" train --scenario "$sc" --episodes 200 --seed 3 --out "$tmp/r" --resume > "$tmp/log2" 2>&1 || { cat "$tmp/log2"; fail "resume"; }
grep -q "stopped when good" "$tmp/log2" || fail "resumed finished run lost its target"
[[ "$(md5sum < "$tmp/r/metrics.csv")" == "$sum" ]] || fail "resuming a finished run changed metrics.csv"
# A new run into the directory of another, without --resume, is refused: the run stays as it was.
pol=$(md5sum < "$tmp/r/policy.pt")
set +e
"$bin" train --scenario "$sc" --episodes 20 --seed 4 --out "$tmp/r" > /dev/null 2> "$tmp/err"; rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q -- "--out $tmp/r: holds a training run (checkpoint.pt); --resume continues it" "$tmp/err" \
  || { cat "$tmp/err"; fail "a fresh train over an existing run: rc $rc"; }
[[ "$(md5sum < "$tmp/r/metrics.csv")" == "$sum" && "$(md5sum < "$tmp/r/policy.pt")" == "$pol" ]] || fail "the refused run changed the old one"
if command -v gnuplot > /dev/null; then
  for x in steps wall; do
    "$bin" plot curves --input "$tmp/r" --x "$x" --window 4 --out "$tmp/$x.png" > /dev/null || fail "plot --x $x"
    [[ $(stat -c %s "$tmp/$x.png") -gt 10000 ]] || fail "curves --x $x PNG too small"
  done
fi
# Bad input: one line, exit 2.
expect2() {
  local what=$1 needle=$2; shift 2
  set +e; "$@" > "$tmp/out" 2> "$tmp/err"; local rc=$?; set -e
  [[ $rc -eq 2 ]] || { cat "$tmp/err"; fail "$what: exit $rc, expected 2"; }
  grep -qF -- "$needle" "$tmp/err" || { cat "$tmp/err"; fail "$what: message lacks '$needle'"; }
}
expect2 "--until-success 1.5" "--until-success 1.5" "$bin" train --scenario "$sc" --episodes 1 --out "$tmp/b" --until-success 1.5
expect2 "--until-success without validation" "needs validation" "$bin" train --scenario "$sc" --episodes 1 --out "$tmp/b" \
  --until-success 0.9 --set validation.every_episodes=0
expect2 "--threads -1" "--threads: must be a whole number in [0, 1024]" "$bin" train --scenario "$sc" --episodes 1 --out "$tmp/b" --threads -1
# --threads: an on-policy run takes two threads by default on two cores or more, and the count does not change it.
ppo=(--algo mappo --episodes 6 --seed 2 --set num_envs=2 --set ppo.rollout_steps=32 --set hidden=16
     --set validation.every_episodes=0 --set checkpoint_every_episodes=100)
"$bin" train --scenario "$sc" "${ppo[@]}" --out "$tmp/p0" > "$tmp/p0.log" 2>&1 || { cat "$tmp/p0.log"; fail "mappo default threads"; }
want=1; [[ $(nproc) -ge 2 ]] && want=2
grep -q "2 envs, $want thread" "$tmp/p0.log" || { head -2 "$tmp/p0.log"; fail "mappo default: expected $want thread(s)"; }
# The run's own accounting: CPU per wall second, the spinning, and the useful work (CPU minus spinning).
python3 - "$tmp/p0.log" <<'PY' || fail "cores line"
import re, sys
line = [l for l in open(sys.argv[1]) if l.startswith("cores: ")]
assert len(line) == 1, line
m = re.match(r"cores: CPU ([0-9.]+) of the machine's (\d+) \(\d+ %\), spinning ([0-9.]+), useful work ([0-9.]+) cores", line[0])
assert m, line[0]
cpu, spin, useful = float(m[1]), float(m[3]), float(m[4])
assert 0 < cpu and 0 <= spin <= cpu and abs(cpu - spin - useful) <= 0.011, line[0]
PY
"$bin" train --scenario "$sc" "${ppo[@]}" --threads 1 --out "$tmp/p1" > /dev/null 2>&1 || fail "mappo --threads 1"
cmp -s "$tmp/p0/metrics.csv" "$tmp/p1/metrics.csv" || fail "mappo: metrics.csv differs between thread counts"
cmp -s "$tmp/p0/learner.csv" "$tmp/p1/learner.csv" || fail "mappo: learner.csv differs between thread counts"
# Without --algo the config's algo: decides (the run's own config on --resume); a contradicting --algo is refused.
"$bin" train --scenario "$sc" --config "$tmp/p0/config.yaml" --episodes 6 --seed 2 --out "$tmp/p2" > "$tmp/p2.log" 2>&1 \
  || { cat "$tmp/p2.log"; fail "train --config of a mappo run without --algo"; }
grep -q "^train mappo on" "$tmp/p2.log" || { head -2 "$tmp/p2.log"; fail "train --config: expected the config's algo (mappo)"; }
cmp -s "$tmp/p0/metrics.csv" "$tmp/p2/metrics.csv" || fail "train --config of a run's config.yaml: metrics.csv differs"
"$bin" train --scenario "$sc" --episodes 8 --seed 2 --resume --out "$tmp/p2" > "$tmp/p3.log" 2>&1 \
  || { cat "$tmp/p3.log"; fail "--resume of a mappo run without --algo"; }
expect2 "--algo against the config's algo" "disagrees with --algo brnn" "$bin" train --scenario "$sc" --algo brnn \
  --config "$tmp/p0/config.yaml" --episodes 1 --out "$tmp/b"
old="$src/models/3v1_fan/brnn/metrics.csv"
if [[ -f "$old" ]] && head -1 "$old" | grep -q "collisions$"; then
  expect2 "--x steps on a file without env_steps" "has no env_steps" "$bin" plot curves --input "$old" --x steps --out "$tmp/o.png"
fi
echo ok
