#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks (as root), builds healdem and installs its Python
# package for Debian's /usr/bin/python3 (and so for `yade`). Safe to run again: it only calls
# apt-get when a package is missing and rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(g++ make cmake libeigen3-dev pybind11-dev python3-dev python3-numpy python3-matplotlib
          python3-pandas python3-pytest python3-tqdm python3-distributed libgtest-dev libxsimd-dev yade)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  apt-get update
  DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3
cmake --build build -j"$(nproc)"
cmake --install build
