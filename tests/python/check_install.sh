#!/usr/bin/env bash
# Installs the build into a temporary prefix and imports the installed fvr package from there
# (its RPATH must find the installed libfvr_core and libfvr_io, not the build tree's).
#   check_install.sh BUILD PYTHON CONFIGURED_PREFIX PYTHON_INSTALL_DIR
# The package must land where the interpreter looks for packages under that prefix: the site
# directories the interpreter searches under the configured prefix (/usr, /usr/local), moved
# to the temporary prefix; for another prefix, the site directory of Debian's site.py for it.
set -euo pipefail
build=$1
python=$2
configured=$3
dir=$4
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > /dev/null
site=$prefix/$dir
test -f "$site/fvr/__init__.py" || { echo "no fvr package in $site" >&2; exit 1; }

# The interpreter's own answer, without PYTHONPATH: where it searches under the configured
# prefix, and so under the temporary one.
env -u PYTHONPATH "$python" - "$configured" "$prefix" "$dir" <<'PY'
import os
import site
import sys

configured, prefix, rel = sys.argv[1].rstrip("/"), sys.argv[2], sys.argv[3]
under = [p for p in sys.path
         if p.startswith(configured + "/lib/") and p.endswith(("dist-packages", "site-packages"))]
if not under:  # a prefix the interpreter does not search by itself: site.py's dirs for it
    under = [p for p in site.getsitepackages([configured])
             if not p.startswith(configured + "/local/")]
expected = [prefix + p[len(configured):] for p in under]
installed = os.path.join(prefix, rel)
assert installed in expected, (installed, expected)
if configured in ("/usr", "/usr/local"):
    assert os.path.join(configured, rel) in sys.path, (os.path.join(configured, rel), sys.path)
print("the package lands in", rel, "searched under", configured)
PY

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
