#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the demo on the shipped defaults
# (heuristic and shipped policies on all three paper scenarios; tables and figures under out/demo).
# Usage: scripts/demo.sh [uavpursuit demo flags...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
exec build/uavpursuit demo "$@"
