#!/usr/bin/env bash
# The scaling study: fvr bench over N = 64..512 and over kernels, then docs/performance.md and
# docs/images/scaling.png. Run from the repository root after building (bash scripts/demo.sh):
#   bash bench/run.sh            # full study (a few minutes on 2 cores, 3 GiB of memory)
#   SIZES="64 128" bash bench/run.sh
set -euo pipefail
cd "$(dirname "$0")/.."
fvr=build/fvr
sizes=${SIZES:-"64 128 256 512"}
out=bench/results
mkdir -p "$out" docs/images
host=$(hostname | tr -c 'A-Za-z0-9_.\n-' _)
scaling="$out/scaling-$host.jsonl"
kernels="$out/kernels-$host.jsonl"
: > "$scaling"
: > "$kernels"

# Per-view time against N: default settings, one voxel per pixel, a 2N x 2N image
for n in $sizes; do
  views=100; rviews=5
  [ "$n" -ge 512 ] && { views=40; rviews=2; }
  echo "N=$n" >&2
  $fvr bench --phantom blobs --size-3d "$n" --views $views --raysum-views $rviews \
    --size $((2 * n))x$((2 * n)) --json >> "$scaling"
done

# Kernels and widths at N = 256 (Fourier only)
kn=256
for spec in "nearest 1" "trilinear 2" $(for w in 3 4 5 6 7 8; do echo "hamming-sinc:$w"; done) \
            $(for w in 3 4 5 6 7 8; do echo "kaiser-bessel:$w"; done); do
  k=${spec%%[ :]*}; w=${spec##*[ :]}
  echo "kernel $k $w" >&2
  $fvr bench --phantom blobs --size-3d $kn --views 50 --raysum-views 0 --size $((2 * kn))x$((2 * kn)) \
    --kernel "$k" --kernel-width "$w" --json >> "$kernels"
done

# Accuracy first (--tolerance 1e-5), and the batch path, at N = 256
echo "tolerance 1e-5, batch" >&2
$fvr bench --phantom blobs --size-3d $kn --views 50 --raysum-views 0 --size $((2 * kn))x$((2 * kn)) \
  --tolerance 1e-5 --batch --json >> "$kernels"
$fvr bench --phantom blobs --size-3d $kn --views 50 --raysum-views 0 --size $((2 * kn))x$((2 * kn)) \
  --batch --json >> "$kernels"

bash bench/report.sh "$scaling" "$kernels"
