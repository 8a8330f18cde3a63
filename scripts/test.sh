#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole default test suite (what CI runs).
# Usage: scripts/test.sh [ctest args...]     e.g. scripts/test.sh -L core
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
cd build
ctest --output-on-failure -j"$(nproc)" -LE slow "$@"
