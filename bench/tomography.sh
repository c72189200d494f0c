#!/usr/bin/env bash
# The reconstruction benchmark (docs/tomography.md): fvr reconstruct against filtered
# back-projection with scikit-image (Debian python3-skimage) on the same sinograms. Run from
# the repository root after building (Release):
#   bash bench/tomography.sh            # all cases but cg at 256^3, about 4.5 minutes on 2 cores
#   bash bench/tomography.sh --quick    # Shepp-Logan 128^3 only
#   bash bench/tomography.sh --cg-256   # also cg on the 256^3 case, about 8 minutes
set -euo pipefail
cd "$(dirname "$0")/.."
exec /usr/bin/python3 bench/tomography.py "$@"
