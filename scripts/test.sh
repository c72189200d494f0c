#!/usr/bin/env bash
# Installs what fvr needs, builds it, and runs the whole test suite: the release build with
# every test, the installed package used by the examples, the viewer's end-to-end test in
# Chromium, then the library core under AddressSanitizer and UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
# Each stage's heading says how long the run has taken so far
heading() { printf '== %s (at %dm%02ds)\n' "$1" $((SECONDS / 60)) $((SECONDS % 60)); }
bash scripts/install-deps.sh
jobs=$(nproc)

heading "release build and tests"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"
ctest --test-dir build --output-on-failure -j "$jobs"

heading "the installed package: the examples built against it in a fresh folder"
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
cmake --install build --prefix "$stage/prefix" > /dev/null
cmake -S examples -B "$stage/examples" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$stage/prefix"
cmake --build "$stage/examples" -j "$jobs"
"$stage/examples/check_accuracy"
(cd "$stage" && "$stage/examples/render_views" > /dev/null && test -s view_3.png)
if [ -x "$stage/examples/distributed_views" ]; then  # the package built with MPI
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_mpi_yield_when_idle=1 \
    mpiexec --oversubscribe -np 2 "$stage/examples/distributed_views"
fi
"$stage/prefix/bin/fvr" info > /dev/null

# Whatever FFTW wisdom this machine's user has cached stays out of the tests' plans
export FVR_CACHE_DIR="$stage/fftw-cache"

heading "the viewer in a real browser (Debian's Chromium driven by Playwright)"
if ! command -v chromium > /dev/null; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium
fi
bash tests/e2e/run.sh "$(pwd)/build/fvr"

heading "sanitizer build of the core (ASan + UBSan) and its tests, built without MPI (the optional part)"
# Line tables only (-g1): the sanitizers' reports keep their files and lines, and the resamplers
# compile in a third of the time they take with full debug information
cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=Debug -DFVR_SANITIZE=ON \
  -DFVR_BUILD_IO=OFF -DFVR_MPI=OFF -DCMAKE_CXX_FLAGS="-O1" -DCMAKE_CXX_FLAGS_DEBUG="-g1"
cmake --build build-sanitize -j "$jobs"
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  ctest --test-dir build-sanitize --output-on-failure -j "$jobs"
heading "all passed"
