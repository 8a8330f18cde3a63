#!/usr/bin/env bash
# Installs every Debian package uavpursuit needs (idempotent; needs root or sudo), then the npm packages of
# web/ (three.js for `uavpursuit replay` and esbuild to bundle it, playwright-core for its browser test) pinned
# by web/package-lock.json, and the replay's three.js bundle (web/bundle.mjs).
# Usage: scripts/setup.sh [--no-torch | --python-bench | --fuzz]
#   --no-torch: core only, no LibTorch learners
#   --python-bench: also Debian's python3-torch (the same LibTorch) for bench/python_compare.py and the
#                   Python learning example (examples/python/)
#   --fuzz: also clang and its runtime (libFuzzer, ASan, UBSan) for scripts/fuzz.sh and scripts/sanitize.sh
# The Python API (python/, built when pybind11 and NumPy are found) needs pybind11-dev, python3-dev,
# python3-numpy; its tests need python3-pytest. They are for Debian's /usr/bin/python3.
set -euo pipefail
pkgs=(cmake g++ make libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
      libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox libboost-math-dev libssl-dev zlib1g-dev
      nodejs chromium   # nodejs (with npm): web/ assets; chromium: the replay's browser test (tests/web/)
      pybind11-dev python3-dev python3-numpy python3-pytest  # the Python API (python/) and its tests
      libopenmpi-dev openmpi-bin)  # `mpirun -np K uavpursuit experiment` (studies over MPI ranks, SLURM)
case "${1:-}" in
  ""|--no-torch|--python-bench|--fuzz) ;;
  *) echo "setup: unknown option '$1' (use --no-torch, --python-bench or --fuzz)" >&2; exit 2 ;;
esac
if [[ "${1:-}" != "--no-torch" ]]; then
  # OpenBLAS (OpenMP flavour): Debian's reference BLAS made a small BiGRU ~3.7x slower here.
  pkgs+=(libtorch-dev libopenblas0-openmp)
fi
if [[ "${1:-}" == "--python-bench" ]]; then pkgs+=(python3-torch); fi
if [[ "${1:-}" == "--fuzz" ]]; then pkgs+=(clang libclang-rt-dev); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if (( ${#missing[@]} )); then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi
# web/node_modules from the lock file (npm ci), again whenever the lock file differs from the one installed
# (a copy is kept in node_modules: npm's own node_modules/.package-lock.json is rewritten by other npm commands,
# so its time says nothing).
web="$(cd "$(dirname "$0")/.." && pwd)/web"
if ! cmp -s "$web/package-lock.json" "$web/node_modules/.uavp-installed-lock.json"; then
  echo "setup: npm ci in web/"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error && cp package-lock.json node_modules/.uavp-installed-lock.json)
else
  echo "setup: web/node_modules up to date"
fi
# The three.js bundle `uavpursuit replay` inlines (only what the viewer uses; rewritten only when it changes).
node "$web/bundle.mjs"
