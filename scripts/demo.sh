#!/usr/bin/env bash
# Installs what fvr needs, builds it and renders the built-in Shepp-Logan phantom to fvr.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
build/fvr render --invert -o fvr.png
echo "wrote $(pwd)/fvr.png"
