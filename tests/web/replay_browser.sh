#!/usr/bin/env bash
# The replay in a real browser: records two short 3v1 episodes (two methods, one initial condition, a lossy
# channel so links come and go) and a 5v2 one, writes replays, and drives them in headless Debian chromium with
# playwright-core (replay_browser_test.mjs; the recordings go along so the test checks the links drawn against
# their link masks). Skipped (exit 77) when chromium or web/node_modules is missing:
# scripts/setup.sh installs both. Screenshots go to ARTIFACTS (default: ./browser_artifacts, i.e. build/).
# Usage: replay_browser.sh BIN SRC [ARTIFACTS]
set -euo pipefail
bin=$1 src=$2 art=${3:-$PWD/browser_artifacts}
chromium=${UAVP_CHROMIUM:-/usr/bin/chromium}
if [[ ! -x "$chromium" ]]; then echo "SKIP: $chromium not found (scripts/setup.sh installs Debian's chromium)"; exit 77; fi
if [[ ! -d "$src/web/node_modules/playwright-core" || ! -f "$src/web/node_modules/.uavp/three-bundle.txt" ]]; then
  echo "SKIP: $src/web/node_modules is not installed (scripts/setup.sh runs npm ci and web/bundle.mjs in web/)"; exit 77
fi
if ! command -v node > /dev/null; then echo "SKIP: node not found (scripts/setup.sh installs nodejs)"; exit 77; fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$art"
# 3v1 fan, episode 0 of seed 3: both methods capture (the heuristic at 26.75 s); 30 % message loss.
for m in heuristic intercept; do
  "$bin" eval --scenario "$src/scenarios/3v1_fan.yaml" --policy $m --episodes 1 --seed 3 --threads 1 \
      --comms "loss: 0.3" --record "$tmp/$m.csv" --record-episodes 1 > /dev/null
done
"$bin" replay --input "$tmp/heuristic.csv" --input "$tmp/intercept.csv" --label heuristic --label intercept \
    --out "$art/replay_3v1.html" > /dev/null
"$bin" eval --scenario "$src/scenarios/5v2.yaml" --policy heuristic --episodes 1 --seed 1 --threads 1 \
    --record "$tmp/5v2.csv" --record-episodes 1 > /dev/null
"$bin" replay --input "$tmp/5v2.csv" --out "$art/replay_5v2.html" > /dev/null
node "$src/tests/web/replay_browser_test.mjs" --web "$src/web" --chromium "$chromium" --out "$art" \
    --csv "replay_3v1.html=$tmp/heuristic.csv,$tmp/intercept.csv" --csv "replay_5v2.html=$tmp/5v2.csv" \
    "$art/replay_3v1.html" "$art/replay_5v2.html"
