#!/usr/bin/env bash
# Corrupted files the program wrote and reads back (docs/integrity.md): a flipped byte in a shipped policy (its
# checksum footer and its manifest's SHA-256), in a checkpoint and in done.json is refused with one line naming
# the file, exit 2; an old policy file without checksum runs with a one-line warning; a write that fails for
# lack of space (a file-size limit standing in for a full disk) is one line, exit 2, and the last good
# checkpoint still resumes to the uninterrupted result.
set -eu
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
sc="$src/scenarios/3v1_fan.yaml"
# Flips the byte at offset $2 of file $1 (xor 0x20).
flip() { python3 -c "import sys; p, o = sys.argv[1], int(sys.argv[2]); b = bytearray(open(p, 'rb').read()); b[o] ^= 0x20; open(p, 'wb').write(b)" "$1" "$2"; }
# expect_refused <needle> <cmd...>: exit 2, one stderr line holding the needle.
expect_refused() {
  local needle=$1; shift
  set +e; "$@" > "$tmp/out" 2> "$tmp/err"; local rc=$?; set -e
  [[ $rc -eq 2 ]] || { cat "$tmp/err"; fail "exit $rc, not 2: $*"; }
  grep -q -- "$needle" "$tmp/err" || { cat "$tmp/err"; fail "no '$needle' in the error of: $*"; }
  [[ $(grep -c . "$tmp/err") -eq 1 ]] || { cat "$tmp/err"; fail "the error is not one line: $*"; }
}
if "$bin" train --help 2>&1 | grep -q "needs a LibTorch build"; then echo "skip: no LibTorch"; exit 0; fi

# A shipped model: byte 1000 of policy.pt flipped in a copy of its directory (the manifest finds it first).
cp -r "$src/models/3v1_fan/brnn" "$tmp/model"
"$bin" eval --scenario "$sc" --policy "$tmp/model/policy.pt" --episodes 2 --seed 1 > /dev/null 2> "$tmp/err" ||
  { cat "$tmp/err"; fail "the intact copy of the shipped model did not evaluate"; }
[[ ! -s "$tmp/err" ]] || { cat "$tmp/err"; fail "the intact shipped model gave a warning"; }
flip "$tmp/model/policy.pt" 1000
expect_refused "$tmp/model/policy.pt: corrupted policy file (its SHA-256 differs from the one" \
  "$bin" eval --scenario "$sc" --policy "$tmp/model/policy.pt" --episodes 2 --seed 1
# Without the manifest its checksum footer finds it.
rm "$tmp/model/manifest.json"
expect_refused "$tmp/model/policy.pt: corrupted policy file (SHA-256 mismatch)" \
  "$bin" eval --scenario "$sc" --policy "$tmp/model/policy.pt" --episodes 2 --seed 1
# An old policy file (the archive alone, as written before checksums): runs, one warning line.
cp "$src/models/3v1_fan/brnn/policy.pt" "$tmp/new.pt"
head -c $(( $(stat -c %s "$tmp/new.pt") - 125 )) "$tmp/new.pt" > "$tmp/old.pt"
"$bin" eval --scenario "$sc" --policy "$tmp/old.pt" --episodes 2 --seed 1 > /dev/null 2> "$tmp/err" || fail "old policy file refused"
[[ $(grep -c "warning: $tmp/old.pt: policy file has no checksum" "$tmp/err") -eq 1 ]] || { cat "$tmp/err"; fail "no one-line warning"; }

# A checkpoint: a tiny run stopped after 2 episodes, byte 500 flipped, resume refused.
cfg="$src/fuzz/train_tiny.yaml"
train() { "$bin" train --scenario "$sc" --algo brnn --config "$cfg" --episodes 4 --seed 3 "$@"; }
train --out "$tmp/ref" > /dev/null
train --out "$tmp/run" --stop-after 2 > /dev/null
cp "$tmp/run/checkpoint.pt" "$tmp/good.pt"
flip "$tmp/run/checkpoint.pt" 500
expect_refused "$tmp/run/checkpoint.pt: corrupted checkpoint (SHA-256 mismatch)" train --out "$tmp/run" --resume
cp "$tmp/good.pt" "$tmp/run/checkpoint.pt"

# The disk fills while the resumed run writes: one line, exit 2, nothing it had is damaged. (bash's ulimit -f is the
# file-size limit in 1024-byte blocks; SIGXFSZ ignored so the write fails with EFBIG as on a full disk.)
limit_blocks=$(( $(stat -c %s "$tmp/good.pt") / 1024 - 2 ))
set +e
( trap '' XFSZ; ulimit -f "$limit_blocks"; exec "$bin" train --scenario "$sc" --algo brnn --config "$cfg" \
    --episodes 4 --seed 3 --out "$tmp/run" --resume ) > /dev/null 2> "$tmp/err"
rc=$?
set -e
[[ $rc -eq 2 ]] || { cat "$tmp/err"; fail "full disk: exit $rc, not 2"; }
grep -q "write failed (File too large); the previous file is unchanged" "$tmp/err" || { cat "$tmp/err"; fail "full disk: message"; }
[[ $(grep -c . "$tmp/err") -eq 1 ]] || { cat "$tmp/err"; fail "full disk: not one line"; }
ls "$tmp/run" | grep -q '\.tmp\.' && fail "full disk: a temporary file was left: $(ls "$tmp/run")"
cmp -s "$tmp/run/checkpoint.pt" "$tmp/good.pt" || fail "full disk: the checkpoint changed"
# ... and with space again the run resumes to the uninterrupted result, bit for bit.
train --out "$tmp/run" --resume > /dev/null
cmp -s "$tmp/run/policy.pt" "$tmp/ref/policy.pt" || fail "resumed policy differs from the uninterrupted run's"
cmp -s "$tmp/run/metrics.csv" "$tmp/ref/metrics.csv" || fail "resumed metrics differ from the uninterrupted run's"

# A resumed run trains on what it started on: a scenario file edited since (a value, not a comment) or an edited
# channel.yaml is refused; a comment added resumes.
cp "$sc" "$tmp/sc.yaml"
"$bin" train --scenario "$tmp/sc.yaml" --algo brnn --config "$cfg" --episodes 4 --seed 3 --comms "loss: 0.2" \
  --out "$tmp/edit" --stop-after 2 > /dev/null
sed -i 's/capture_radius_m: 60/capture_radius_m: 61/' "$tmp/sc.yaml"
expect_refused "$tmp/edit/checkpoint.pt: the run was trained on scenario 3v1_fan as it was then; $tmp/sc.yaml has been edited since" \
  "$bin" train --scenario "$tmp/sc.yaml" --out "$tmp/edit" --episodes 4 --seed 3 --resume
# Edited back in another spelling of the same value, with a comment: the same scenario.
sed -i 's/capture_radius_m: 61/capture_radius_m:   60.0   # edited back, with a comment/' "$tmp/sc.yaml"
cp "$tmp/edit/channel.yaml" "$tmp/channel.keep"
sed -i 's/0.2/0.3/' "$tmp/edit/channel.yaml"
cmp -s "$tmp/edit/channel.yaml" "$tmp/channel.keep" && fail "the edit did not change channel.yaml"
expect_refused "$tmp/edit/checkpoint.pt: the run was trained over the channel" \
  "$bin" train --scenario "$tmp/sc.yaml" --out "$tmp/edit" --episodes 4 --seed 3 --resume
{ echo "# the channel of this run"; cat "$tmp/channel.keep"; } > "$tmp/edit/channel.yaml"  # annotated: the same channel
expect_refused "--comms: the run in $tmp/edit was trained over the channel {loss: 0.2," \
  "$bin" train --scenario "$tmp/sc.yaml" --out "$tmp/edit" --episodes 4 --seed 3 --resume --comms "loss: 0.2000004"
"$bin" train --scenario "$tmp/sc.yaml" --out "$tmp/edit" --episodes 4 --seed 3 --resume --comms "{loss: 0.20}" > /dev/null 2> "$tmp/err" ||
  { cat "$tmp/err"; fail "resume after a comment-only edit refused"; }

# An experiment directory: an edited done.json is refused by the report.
cat > "$tmp/exp.yaml" <<YAML
title: integrity
scenarios:
  - {name: 3v1_fan, file: $src/scenarios/3v1_fan.yaml, episodes: 2}
methods:
  - {name: brnn, algo: brnn, config: $cfg}
  - {name: heuristic, algo: heuristic}
reference: brnn
seeds: [1]
eval: {episodes: 4, seed: 7}
YAML
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/exp" --no-figures > /dev/null
cp "$tmp/exp.yaml" "$tmp/exp_first.yaml"  # exp.yaml is edited below
grep -q '"checksum": "sha256:' "$tmp/exp/study.json" || fail "study.json has no checksum"
done_json="$tmp/exp/runs/3v1_fan/brnn/seed1/done.json"
grep -q '"checksum": "sha256:' "$done_json" || fail "done.json has no checksum"
# A re-run after the scenario file was edited under the same path is refused (its finished runs and evaluations
# were made on the file as it was); a comment-only edit is the same study.
sed -i "s|file: $src/scenarios/3v1_fan.yaml|file: $tmp/sc.yaml|" "$tmp/exp.yaml"
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/exp2" --no-figures > /dev/null
echo "# a comment" >> "$tmp/sc.yaml"
"$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/exp2" --no-figures > /dev/null 2> "$tmp/err" ||
  { cat "$tmp/err"; fail "experiment re-run after a comment-only edit refused"; }
sed -i 's/time_limit_s: 120/time_limit_s: 119/' "$tmp/sc.yaml"
expect_refused "done.json: made on $tmp/sc.yaml as it was then; the file has been edited since" \
  "$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/exp2" --no-figures
rm -r "$tmp/exp2/runs"  # the evaluations are checked too
expect_refused ".episodes.csv.sha256.json: made on $tmp/sc.yaml as it was then" \
  "$bin" experiment --config "$tmp/exp.yaml" --out "$tmp/exp2" --no-figures
# The same for what else a study names: a policy-file method's file replaced, a transfer target edited so that
# a refused policy now runs (a refusal is tried again), an unfinished run's scenario edited before
# --report-partial (refused before anything is evaluated).
cp "$sc" "$tmp/sc2.yaml"
sed -e 's/teams: {pursuers: 3, evaders: 1}/teams: {pursuers: 2, evaders: 1}/' -e 's/^name: 3v1_fan/name: fan_copy/' "$sc" > "$tmp/tr.yaml"
cp "$src/models/3v1_fan/maddpg/policy.pt" "$tmp/mad.pt"
cat > "$tmp/exp3.yaml" <<YAML
scenarios:
  - {name: 3v1_fan, file: $tmp/sc2.yaml, episodes: 40, transfer: [{file: $tmp/tr.yaml}]}
methods:
  - {name: brnn, algo: brnn, config: $cfg}
  - {name: mad, policy: $tmp/mad.pt}
seeds: [1]
eval: {episodes: 2, seed: 7}
YAML
"$bin" experiment --config "$tmp/exp3.yaml" --out "$tmp/exp3" --no-figures --stop-after 2 > /dev/null  # brnn unfinished
"$bin" experiment --config "$tmp/exp3.yaml" --out "$tmp/exp3" --no-figures --report-partial > /dev/null  # the others evaluated
[[ -f "$tmp/exp3/eval/3v1_fan/transfer/tr/mad/seed0.refused.txt" ]] || fail "the 3v1 MADDPG policy was not refused on 2v1"
sed -i 's/teams: {pursuers: 2, evaders: 1}/teams: {pursuers: 3, evaders: 1}/' "$tmp/tr.yaml"
"$bin" experiment --config "$tmp/exp3.yaml" --out "$tmp/exp3" --no-figures --report-partial > /dev/null 2> "$tmp/err" ||
  { cat "$tmp/err"; fail "re-run after the transfer target was edited"; }
[[ -f "$tmp/exp3/eval/3v1_fan/transfer/tr/mad/seed0.refused.txt" ]] && fail "a stale refusal was kept after its target was edited"
[[ -f "$tmp/exp3/eval/3v1_fan/transfer/tr/mad/seed0.episodes.csv" ]] || fail "the edited target was not evaluated"
cp "$src/models/3v1_triangle/maddpg/policy.pt" "$tmp/mad.pt"
expect_refused "mad/seed0.episodes.csv.sha256.json: made on $tmp/mad.pt (method mad's policy) as it was then" \
  "$bin" experiment --config "$tmp/exp3.yaml" --out "$tmp/exp3" --no-figures --report-partial
cp "$src/models/3v1_fan/maddpg/policy.pt" "$tmp/mad.pt"
sed -i 's/time_limit_s: 120/time_limit_s: 119/' "$tmp/sc2.yaml"
expect_refused "brnn/seed1/made_on.json: made on $tmp/sc2.yaml as it was then" \
  "$bin" experiment --config "$tmp/exp3.yaml" --out "$tmp/exp3" --no-figures --report-partial
# A study naming a file that is not a policy file is refused before anything is written (not after its
# training runs).
head -c 100 /dev/urandom > "$tmp/junk.pt"
sed "s|policy: $tmp/mad.pt|policy: $tmp/junk.pt|" "$tmp/exp3.yaml" > "$tmp/exp4.yaml"
expect_refused "junk.pt: not a policy file" "$bin" experiment --config "$tmp/exp4.yaml" --out "$tmp/exp4" --no-figures
[[ -e "$tmp/exp4/study.json" || -e "$tmp/exp4/runs" ]] && fail "a refused study wrote into its --out"
# A run's log edited after it finished (done.json records the SHA-256 of metrics.csv, validation.csv and
# learner.csv) is refused by the report, not drawn; the run writes it again from its checkpoint.
metrics="$tmp/exp/runs/3v1_fan/brnn/seed1/metrics.csv"
cp "$metrics" "$tmp/metrics.before"
echo "9,1.0,1,1,1" >> "$metrics"
expect_refused "$metrics: not the log the run wrote" "$bin" report "$tmp/exp"
rm "$done_json"
"$bin" experiment --config "$tmp/exp_first.yaml" --out "$tmp/exp" --no-figures > /dev/null 2> "$tmp/err" ||
  { cat "$tmp/err"; fail "the study did not finish its run again"; }
cmp -s "$metrics" "$tmp/metrics.before" || fail "the run did not write its metrics.csv again from its checkpoint"
"$bin" report "$tmp/exp" --no-figures > /dev/null || fail "report after the run wrote its log again"
# A study's recording cut at a line boundary (it still parses) is refused by the report; deleted, the study
# records it again (the same bytes).
traj="$tmp/exp/eval/3v1_fan/heuristic/seed0.trajectory.csv"
cp "$traj" "$tmp/traj.before"
head -n 20 "$tmp/traj.before" > "$traj"
expect_refused "$traj: not the recording the evaluation wrote" "$bin" report "$tmp/exp"
rm "$traj"
"$bin" experiment --config "$tmp/exp_first.yaml" --out "$tmp/exp" --no-figures > /dev/null 2> "$tmp/err" ||
  { cat "$tmp/err"; fail "the study did not record the lost trajectory again"; }
cmp -s "$traj" "$tmp/traj.before" || fail "the recording made again differs"
sed -i 's/"episodes": 2,/"episodes": 3,/' "$done_json"
expect_refused "$done_json: corrupted" "$bin" report "$tmp/exp" --no-figures
echo "cli_corrupted_files: ok"
