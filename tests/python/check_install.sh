#!/usr/bin/env bash
# Installs the build into a temporary prefix and imports the installed fvr package from there
# (its RPATH must find the installed libfvr_core and libfvr_io, not the build tree's).
set -euo pipefail
build=$1
python=$2
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > /dev/null
site=$(find "$prefix" -type d -path '*/python3/dist-packages' | head -n 1)
test -n "$site"
cd "$prefix"
PYTHONPATH=$site "$python" - "$prefix" <<'PY'
import os
import sys

import fvr

prefix = os.path.realpath(sys.argv[1])
assert os.path.realpath(fvr.__file__).startswith(prefix), fvr.__file__
with open("/proc/self/maps") as f:
    libs = {line.split()[-1] for line in f if "libfvr_" in line}
assert libs and all(os.path.realpath(p).startswith(prefix) for p in libs), libs
volume, geometry = fvr.phantom("blobs", 32)
image = fvr.Spectrum(volume, origin=geometry["origin"], threads=1).project()
assert image.shape == (32, 32) and image.max() > 0
print("installed fvr imports from", os.path.dirname(fvr.__file__))
PY
