#!/usr/bin/env bash
# Makes the binary seeds of fuzz/corpus/: a policy file and a checkpoint of a two-episode training run with
# fuzz/train_tiny.yaml (small networks and replay, so the seeds are small), each once as written (first byte 0:
# the checksum layer) and once as its bare archive (first byte 1: fuzz/fuzz_util.h adds a valid footer).
# Usage: fuzz/make_corpus.sh [BIN (default build/uavpursuit)]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/uavpursuit}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$bin" train --scenario scenarios/3v1_fan.yaml --algo brnn --config fuzz/train_tiny.yaml --episodes 2 --seed 1 \
    --out "$tmp/run" > /dev/null
for kind in policy checkpoint; do
  src="$tmp/run/$kind.pt"; dst="fuzz/corpus/fuzz_${kind/policy/policy_file}"
  mkdir -p "$dst"
  { printf '\x00'; cat "$src"; } > "$dst/$kind.checksummed.pt"
  { printf '\x01'; head -c $(( $(stat -c %s "$src") - 125 )) "$src"; } > "$dst/$kind.archive.pt"
  echo "$dst: $(stat -c %s "$src") bytes"
done
