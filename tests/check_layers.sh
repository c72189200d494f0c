#!/usr/bin/env bash
# The layers the build promises: the core (src/core, include/fvr/*.h) includes only the standard
# library, POSIX system headers, FFTW and its own headers, its wings in order; io (src/io, include/fvr/io) only the
# core, itself and its file libraries; the server never the command line; the Python module only
# the public headers (include/fvr), pybind11, the standard library and its own. Prints each
# offending line and exits 1.
set -uo pipefail
root=${1:-$(dirname "$0")/..}
cd "$root"
status=0
fail() {
  echo "layer violation: $1" >&2
  status=1
}
core_files=$(ls src/core/*/*.{h,cpp} src/core/*/*/*.{h,cpp} include/fvr/*.h 2>/dev/null)
for f in $core_files; do
  while IFS= read -r line; do
    inc=$(sed -E 's/^#include[[:space:]]*[<"]([^>"]+)[>"].*/\1/' <<< "$line")
    case "$line" in
      *'<'*)
        # <vector>, <sys/mman.h>, <fftw3.h>, <immintrin.h>-style headers
        [[ $inc =~ ^[a-z_0-9]+$ || $inc =~ ^sys/[a-z_]+\.h$ || $inc == fftw3.h ||
           $inc =~ ^(unistd|sched|pthread|immintrin|x86intrin)\.h$ ]] || fail "$f: $line" ;;
      *)
        if [[ $inc == fvr/* ]]; then
          [[ $inc != fvr/io/* && $inc != fvr/mpi/* && -f include/$inc ]] ||
            fail "$f: $line"
        else
          [[ -f src/core/$inc ]] || fail "$f: $line"
        fi ;;
    esac
  done < <(grep -E '^#include' "$f")
done
# The core's wings, each above the ones it may include: util, then resample, then view (the
# quadrature inside it), then tomography and imaging, which include neither each other nor
# anything of a wing above their own. No file stands in src/core itself.
wing_rank() {
  case $1 in
    util) echo 0 ;; resample) echo 1 ;; view) echo 2 ;; tomography | imaging) echo 3 ;; *) echo 9 ;;
  esac
}
for f in src/core/*.{h,cpp}; do
  [[ -e $f ]] && fail "$f: in no wing of src/core"
done
for f in src/core/*/*.{h,cpp} src/core/*/*/*.{h,cpp}; do
  [[ -e $f ]] || continue
  wing=$(cut -d/ -f3 <<< "$f")
  [[ $(wing_rank "$wing") == 9 ]] && fail "$f: src/core/$wing is not a wing"
  while IFS= read -r inc; do
    [[ $inc == fvr/* ]] && continue
    to=${inc%%/*}
    if [[ $to != "$wing" && ($(wing_rank "$to") -ge $(wing_rank "$wing")) ]]; then
      fail "$f includes $inc: wing $to is not below wing $wing"
    fi
  done < <(grep -E '^#include "' "$f" | sed -E 's/^#include "([^"]+)".*/\1/')
done
# The MPI layer (src/mpi, include/fvr/mpi): the core, MPI and FFTW-MPI, never io
for f in src/mpi/* include/fvr/mpi/*; do
  grep -HnE '^#include.*(fvr/io/|CLI/|boost/|itk)' "$f" && fail "$f includes io or the command line"
done
for f in src/io/* include/fvr/io/*; do
  grep -HnE '^#include.*(CLI/|boost/|"(commands|parse|progress|view_server|renderer|access)\.h")' \
    "$f" && fail "$f includes the command line or the server"
done
for f in src/server/*.{h,cpp}; do
  grep -HnE '^#include.*(CLI/|"(commands|parse|progress)\.h")' "$f" &&
    fail "$f includes the command line"
done
for f in python/*.{h,cpp}; do
  while IFS= read -r line; do
    inc=$(sed -E 's/^#include[[:space:]]*[<"]([^>"]+)[>"].*/\1/' <<< "$line")
    case "$line" in
      *'<'*) [[ $inc =~ ^[a-z_0-9]+$ || $inc =~ ^pybind11/[a-z_0-9]+\.h$ ]] || fail "$f: $line" ;;
      *) [[ ($inc == fvr/* && $inc != *..* && -f include/$inc) ||
            ($inc != */* && -f python/$inc) ]] || fail "$f: $line" ;;
    esac
  done < <(grep -E '^#include' "$f")
done
exit $status
