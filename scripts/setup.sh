#!/usr/bin/env bash
# Installs every Debian package uavpursuit needs (idempotent; needs root or sudo).
# Usage: scripts/setup.sh [--no-torch | --python-bench | --fuzz]
#   --no-torch: core only, no LibTorch learners
#   --python-bench: also Debian's python3-torch (the same LibTorch) for bench/python_compare.py
#   --fuzz: also clang and its runtime (libFuzzer, ASan, UBSan) for scripts/fuzz.sh and scripts/sanitize.sh
set -euo pipefail
pkgs=(cmake g++ make libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
      libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox libboost-math-dev libssl-dev)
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
