#!/usr/bin/env bash
# Installs the Debian 12 packages fvr builds and tests with (run as root).
set -euo pipefail
packages=(build-essential cmake ninja-build pkg-config libfftw3-dev libinsighttoolkit5-dev libboost-dev
          libcli11-dev libgtest-dev zlib1g-dev libpng-dev nlohmann-json3-dev
          pybind11-dev python3-dev python3-numpy python3-pytest
          libopenmpi-dev openmpi-bin libfftw3-mpi-dev relion python3-torch)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
