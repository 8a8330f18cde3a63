#!/usr/bin/env bash
# The experiment runner on MPI (study/experiment_mpi.h) gives the files of a single-process run: a tiny study
# (4 training runs of seconds, 6 evaluations; no figures: gnuplot time, and the report is compared without them) run single-process and under `mpirun -np 3`; then a worker rank
# killed mid-run (its whole job goes down), a rerun that resumes and ends identical; the study lock; bad
# input under MPI (one line, exit 2, nothing lost). Skips (77) without mpirun or without an MPI build.
set -u
bin=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
command -v mpirun > /dev/null || { echo "skip: no mpirun (scripts/setup.sh installs openmpi-bin)"; exit 77; }
# OpenMPI refuses root without these; --oversubscribe: 3 ranks on a 2-core machine.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mpi() { mpirun --oversubscribe "$@"; }
if mpi -np 2 "$bin" experiment --config /nonexistent.yaml --out "$tmp/x" 2>&1 | grep -q "no LibTorch\|has no MPI"; then
  echo "skip: this build has no LibTorch or no MPI"; exit 77
fi
small='num_envs: 4, learning_starts: 64, batch_size: 32, checkpoint_every_episodes: 4'
cat > "$tmp/exp.yaml" <<YAML
title: tiny study
scenarios:
  - {name: 3v1_triangle, file: $src/scenarios/3v1_triangle.yaml, episodes: 8}
methods:
  - {name: brnn, algo: brnn, config: $src/configs/brnn.yaml, overrides: {$small}}
  - {name: maddpg, algo: maddpg, config: $src/configs/maddpg.yaml,
     overrides: {$small, validation: {every_episodes: 4, episodes: 4}}}
  - {name: heuristic, algo: heuristic}
  - {name: lead, algo: intercept}
seeds: [1, 2]
eval: {episodes: 12, seed: 5}
parallel_runs: 2
YAML
# What must be identical: every run's reproducible done.json fields and metrics.csv, every evaluation file,
# and the report with its wall-time columns (wall min, episodes/s) and the command line blanked.
fingerprint() {  # dir
  python3 - "$1" <<'PY'
import glob, hashlib, json, os, re, sys
d = sys.argv[1]
out = []
for f in sorted(glob.glob(d + "/runs/*/*/*/done.json")):
    j = json.load(open(f))
    out.append((os.path.relpath(f, d), {k: j.get(k) for k in ("episodes", "updates", "revisions")},
                j.get("target", {}).get("episode")))
for f in sorted(glob.glob(d + "/runs/*/*/*/metrics.csv") + glob.glob(d + "/eval/*/*/*.csv")):
    out.append((os.path.relpath(f, d), hashlib.md5(open(f, "rb").read()).hexdigest()))
lines, cols = [], None
for l in open(d + "/report.md"):
    if l.startswith("Produced by:"): continue
    if l.startswith("|"):
        cells = l.strip().strip("|").split("|")
        if "wall min" in l: cols = [i for i, c in enumerate(cells) if c.strip() in ("wall min", "episodes/s")]
        elif cols: cells = [("-" if i in cols else c) for i, c in enumerate(cells)]
        l = "|".join(cells)
    else:
        cols = None
    lines.append(l.rstrip())
out.append(("report", lines))
print(json.dumps(out, indent=0))
PY
}
t0=$SECONDS
"$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/one" > "$tmp/one.log" 2>&1 || { cat "$tmp/one.log"; fail "single-process"; }
fingerprint "$tmp/one" > "$tmp/one.fp" || fail "fingerprint"
[[ $(grep -c '"runs/' "$tmp/one.fp") -ge 8 ]] || fail "the single-process study lacks runs: $(head -c 300 "$tmp/one.fp")"
t1=$SECONDS
mpi -np 3 "$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/mpi" > "$tmp/mpi.log" 2>&1 || { cat "$tmp/mpi.log"; fail "mpirun -np 3"; }
grep -q "wrote $tmp/mpi/report.md" "$tmp/mpi.log" || fail "rank 0 did not write the report: $(cat "$tmp/mpi.log")"
[[ $(grep -c "^wrote" "$tmp/mpi.log") -eq 1 ]] || fail "more than one rank printed: $(cat "$tmp/mpi.log")"
fingerprint "$tmp/mpi" > "$tmp/mpi.fp"
diff "$tmp/one.fp" "$tmp/mpi.fp" > "$tmp/diff" || { head -40 "$tmp/diff"; fail "mpirun -np 3 differs from one process"; }
# Both workers ran items, training first, longest first (all runs cost the same here: config order).
python3 - "$tmp/mpi/mpi_schedule.json" <<'PY' || fail "schedule"
import json, sys
s = json.load(open(sys.argv[1]))
items = s["items"]
assert s["workers"] == 2 and len(items) == 10, s
assert {e["rank"] for e in items} == {1, 2}, "one worker did everything"
first_eval = min(e["sent_s"] for e in items if e["item"].startswith("eval"))
assert all(e["sent_s"] <= first_eval for e in items if e["item"].startswith("train")), "an evaluation went before training"
PY
t2=$SECONDS
# A rerun under MPI: everything is there, nothing changes.
mpi -np 2 "$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/mpi" > "$tmp/rerun.log" 2>&1 || { cat "$tmp/rerun.log"; fail "rerun"; }
fingerprint "$tmp/mpi" | diff -q - "$tmp/one.fp" > /dev/null || fail "a rerun changed a finished study"

# A worker rank killed mid-run: the rank training triangle/brnn/seed2 kills itself (SIGKILL) right after that
# run's first checkpoint is renamed into place (UAVP_CRASH_POINT, common/atomic_file.cc; deterministic, where
# killing from outside on a timer raced the run's own end under load). OpenMPI takes the job down; rank 0 names
# the items in flight; the rerun (here without MPI) resumes them from their checkpoints and ends identical.
victim=$tmp/kill/runs/3v1_triangle/brnn/seed2
mpi -np 3 -x UAVP_CRASH_POINT="3v1_triangle/brnn/seed2/checkpoint.pt:renamed:1" \
  "$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/kill" > "$tmp/kill.log" 2>&1 &
job=$!
wait "$job"; rc=$?
[[ $rc -ne 0 ]] || fail "mpirun exited 0 after a rank was killed"
# What was lost is recorded in DIR/.inflight (always) and printed by rank 0 on mpirun's SIGTERM; that line goes
# through mpirun's output forwarding while it tears the job down, which once (a CI run, two tests side by side)
# dropped it. So the record is required and the line, when mpirun delivered it, must name the same work.
[[ ! -f "$tmp/kill/report.md" ]] || fail "a killed study wrote its report"
[[ -s "$tmp/kill/.inflight" ]] || fail "no in-flight record left behind"
grep -q "^train 3v1_triangle/brnn/seed2	rank [12]$" "$tmp/kill/.inflight" \
  || fail "the in-flight record does not name the killed run: $(cat "$tmp/kill/.inflight")"
if grep -q "stopped with work items in flight (lost)" "$tmp/kill.log"; then
  grep -q "stopped with work items in flight (lost): .*train 3v1_triangle/brnn/seed2 on rank" "$tmp/kill.log" \
    || fail "rank 0 named other lost work: $(cat "$tmp/kill.log")"
else
  echo "note: mpirun did not forward rank 0's last line (the in-flight record names the work)"
fi
"$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/kill" > "$tmp/resume.log" 2>&1 || { cat "$tmp/resume.log"; fail "resume"; }
grep -q "note: the previous launch on $tmp/kill stopped with .* unfinished: train 3v1_triangle" "$tmp/resume.log" \
  || fail "the rerun did not name what was left unfinished: $(cat "$tmp/resume.log")"
grep -q " resumed$" "$tmp"/kill/runs/*/*/*/revisions.txt \
  || fail "no run was resumed: $(grep . "$tmp"/kill/runs/*/*/*/revisions.txt) (killed: $victim)"
fingerprint "$tmp/kill" > "$tmp/kill.fp"
diff "$tmp/one.fp" "$tmp/kill.fp" > "$tmp/diff" || { head -40 "$tmp/diff"; fail "killed + resumed differs from one process"; }
[[ ! -e "$tmp/kill/.inflight" ]] || fail "a finished study left .inflight"
t3=$SECONDS

# One launcher per directory: a held lock refuses (single process and MPI), one line, exit 2.
sum=$(md5sum < "$tmp/one/report.md")
flock -o "$tmp/one/.lock" sleep 30 &  # -o: the lock is flock's own (not sleep's), released when it is killed
holder=$!
sleep 0.3
"$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/one" > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && grep -q "another \`uavpursuit experiment\` is running on this directory" "$tmp/err" \
  || fail "a held lock did not refuse: rc $rc, $(cat "$tmp/err")"
mpi -np 2 "$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/one" > /dev/null 2> "$tmp/err"; rc=$?
[[ $rc -eq 2 ]] && [[ $(grep -c "^error: " "$tmp/err") -eq 1 ]] && grep -q "is running on this directory" "$tmp/err" \
  || fail "a held lock did not refuse under MPI with one line: rc $rc, $(cat "$tmp/err")"
echo "ok   [lock held, mpirun]: $(grep '^error: ' "$tmp/err")"
kill "$holder"; wait "$holder" 2> /dev/null

# Bad input under MPI: one error line (rank 0), exit 2, nothing written lost.
sed 's/seed: 5/seed: 6/' "$tmp/exp.yaml" > "$tmp/exp2.yaml"
echo "scenarios: [" > "$tmp/broken.yaml"
check_bad() {  # description expected-substring mpirun-args...
  local what=$1 want=$2; shift 2
  mpi "$@" > /dev/null 2> "$tmp/err"; local rc=$?
  [[ $rc -eq 2 ]] && [[ $(grep -c "^error: " "$tmp/err") -eq 1 ]] && grep -q "$want" "$tmp/err" \
    || fail "$what: rc $rc, $(cat "$tmp/err")"
  echo "ok   [$what]: $(grep '^error: ' "$tmp/err")"
}
check_bad "config that does not parse" "broken.yaml" -np 2 "$bin" experiment --no-figures --config "$tmp/broken.yaml" --out "$tmp/one"
check_bad "DIR of another config" "different experiment configuration" -np 2 "$bin" experiment --no-figures --config "$tmp/exp2.yaml" --out "$tmp/one"
check_bad "one rank" "with 1 rank" -np 1 "$bin" experiment --no-figures --config "$tmp/exp.yaml" --out "$tmp/one"
[[ "$(md5sum < "$tmp/one/report.md")" == "$sum" ]] || fail "a refused launch changed the study"
fingerprint "$tmp/one" | diff -q - "$tmp/one.fp" > /dev/null || fail "a refused launch changed the study's files"
echo "mpi_experiment: ok (single $((t1 - t0)) s, mpirun -np 3 $((t2 - t1)) s, kill + resume $((t3 - t2)) s, total $SECONDS s)"
