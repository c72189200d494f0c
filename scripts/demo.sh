#!/usr/bin/env bash
# Installs what fvr needs, builds it, and renders a 256^3 head phantom (the modified
# Shepp-Logan ellipsoids): a 512 x 512 inverted radiograph, fvr.png, and eight frames of an
# orbit around it from the same spectrum, fvr_orbit_0.png ... fvr_orbit_7.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
phantom=(--phantom modified-shepp-logan --size-3d 256 --elevation 15 --invert)
build/fvr render "${phantom[@]}" --azimuth 25 --size 512x512 --pixel-spacing 0.55 -o fvr.png
build/fvr render "${phantom[@]}" --orbit 8 --size 256x256 --pixel-spacing 1.1 -o fvr_orbit_%d.png
echo "wrote $(pwd)/fvr.png and $(pwd)/fvr_orbit_0.png ... fvr_orbit_7.png"
