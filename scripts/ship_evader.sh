#!/usr/bin/env bash
# Ships a learned evader (a `uavpursuit train-evader` output directory) to models/evaders/NAME/: evader.json and
# progress.csv, a manifest.json with the command and revision that made it (read from evader.json), and the
# SHA-256 of each file (scripts/record_checksums.py).
# Usage: scripts/ship_evader.sh TRAIN_DIR NAME     e.g. scripts/ship_evader.sh out/evader 3v1_fan_vs_intercept
set -euo pipefail
cd "$(dirname "$0")/.."
src=${1:?train-evader output directory}; name=${2:?name under models/evaders/}
[[ -f "$src/evader.json" && -f "$src/progress.csv" ]] || { echo "ship_evader: $src has no evader.json/progress.csv" >&2; exit 2; }
dst=models/evaders/$name
mkdir -p "$dst"
cp "$src/evader.json" "$src/progress.csv" "$dst/"
python3 - "$dst" <<'PY'
import csv, json, sys
d = sys.argv[1]
e = json.load(open(f"{d}/evader.json"))
rows = list(csv.DictReader(open(f"{d}/progress.csv")))
best = max(rows, key=lambda r: float(r["validation_score"]))
m = {"kind": "learned evader", "trained_on": e["trained_on"], "trained_against": e["trained_against"],
     "command": e["command"], "source_revision": e["revision"], "generations": len(rows),
     "best_generation": int(best["generation"]), "best_validation_score": float(best["validation_score"]),
     "pursuer_success_at_best": float(best["pursuer_success"]), "training_wall_time_s": float(rows[-1]["wall_s"])}
with open(f"{d}/manifest.json", "w") as f:
    f.write("{\n" + ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in m.items()) + "\n}\n")
PY
python3 scripts/record_checksums.py "$dst"
