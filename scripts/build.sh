#!/usr/bin/env bash
# Configures and builds uavpursuit in build/ (Release). Usage: scripts/build.sh [extra cmake args]
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$(nproc)" 2>&1 | tee -a build.log | grep -E "error|warning: unused|\[100%\]" || true
test -x build/uavpursuit || { echo "build failed; see build.log"; tail -50 build.log; exit 1; }
