#!/usr/bin/env bash
# Writes docs/performance.md and docs/images/scaling.png from fvr bench JSON lines.
#   bash bench/report.sh SCALING.jsonl KERNELS.jsonl
set -euo pipefail
cd "$(dirname "$0")/.."
scaling=$1
kernels=$2
field() {  # the value of key $1 in the flat JSON object $2
  if grep -q "\"$1\": \"" <<< "$2"; then sed -E "s/.*\"$1\": \"([^\"]*)\".*/\1/" <<< "$2"
  else sed -E "s/.*\"$1\": ([^,}]*).*/\1/" <<< "$2"; fi
}
first=$(head -n 1 "$scaling")
cpu=$(field cpu "$first")
threads=$(field threads "$first")
accuracy() {  # worst blob/noise/real error of kernel $1 width $2 padding $3 from docs/accuracy.md
  awk -F'|' -v k="$1" -v w="$2" -v p="$3" '
    { gsub(/ /, "", $2); gsub(/ /, "", $3); gsub(/ /, "", $4) }
    $2 == k && $3 == w && $4 == p { m = 0; for (i = 5; i <= 8; ++i) { v = $i + 0; if (v > m) m = v }
                                    printf "%.1e", m; exit }' docs/accuracy.md
}

# What was measured by hand below the marker stays as it is
marker='<!-- measured by hand, kept by bench/report.sh -->'
kept=$(awk -v m="$marker" 'f || $0 == m { f = 1; print }' docs/performance.md 2> /dev/null || true)

dat=$(mktemp)
{
  echo "# Performance"
  echo
  echo "Measured by \`bash bench/run.sh\` (its raw output is in \`bench/results/\`) on"
  echo "**$cpu, $threads threads**. Each row is one \`fvr bench\` run: blob phantom N³, a 2N × 2N"
  echo "image at one voxel per pixel, random view directions; per-view times are medians (p10–p90)"
  echo "and the raysum (the spatial reference: trilinear, half-voxel steps, same threads) and"
  echo "FFTW's inverse 2-D transform of the image's size alone (the yardstick of a view) are"
  echo "measured in the same run. Peak memory is the whole process."
  echo
  echo "The issue's reference command and its result on this machine:"
  echo
  echo '```'
  echo "fvr bench --phantom blobs --size-3d 256 --views 100 --size 512x512 --json"
  grep '"volume": "blobs phantom 256^3"' "$scaling" | head -n 1 || true
  echo '```'
  echo
  echo "## Per-view time against N (default settings: Kaiser–Bessel m = 5, padding 1.5, float)"
  echo
  echo "| N | image | prepare s | fourier ms (p10–p90) | raysum ms | ratio | 2-D FFT ms | view / 2-D FFT | views/s | peak MiB | spectrum MiB |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|"
  while read -r line; do
    n=$(field volume "$line" | sed -E 's/.* ([0-9]+)\^3.*/\1/')
    printf "| %s | %s | %.2f | %.2f (%.2f–%.2f) | %.0f | %.0f× | %.2f | %.1f× | %.0f | %.0f | %.0f |\n" "$n" \
      "$(field image "$line")" "$(field prepare_s "$line")" "$(field fourier_ms_median "$line")" \
      "$(field fourier_ms_p10 "$line")" "$(field fourier_ms_p90 "$line")" \
      "$(field raysum_ms_median "$line")" "$(field ratio "$line")" \
      "$(field fft2d_ms_median "$line")" "$(field fft2d_ratio "$line")" "$(field views_per_s "$line")" \
      "$(field peak_rss_mb "$line")" "$(field spectrum_mb "$line")"
    echo "$n $(field fourier_ms_median "$line") $(field raysum_ms_median "$line")" >> "$dat"
  done < "$scaling"
  echo
  echo "Growth per doubling of N (fourier; raysum):"
  echo
  awk 'NR > 1 { printf "- %d → %d: %.2f×; %.2f×\n", pn, $1, $2 / pf, $3 / pr } { pn = $1; pf = $2; pr = $3 }' "$dat"
  echo
  echo "![per-view time against N](images/scaling.png)"
  echo
  echo "The dashed lines are the paper's operation counts (section 6), scaled to the measured time"
  echo "at the largest N: resampling 3·4m³(N(1+Z))² multiplications per view (Z = padding − 1),"
  echo "the per-view part of Fourier volume rendering, against N³ samples for ray casting. The"
  echo "one-off 3-D transform costs 6N³log₂N (the prepare column)."
  echo
  echo "## Kernels at N = 256 (512 × 512 image)"
  echo
  echo "Worst error: the largest of the blob, noise and real-volume columns of \`docs/accuracy.md\`"
  echo "for the same kernel, width and padding. Batch: \`Spectrum::project(views)\` (what \`--orbit\`"
  echo "uses), views per second over the whole batch. A kernel given explicitly keeps the period of"
  echo "twice the volume's side for every view; the last two rows are the tolerances' own choices"
  echo '(`--tolerance 1e-5`, then the default), whose periods follow the data (`docs/math.md`,'
  echo '"The period"; at 1e-5 the blob phantom keeps the margin of the side).'
  echo
  echo "| kernel | width | padding | precision | fourier ms (p10–p90) | views/s | batch views/s | worst error |"
  echo "|---|---|---|---|---|---|---|---|"
  while read -r line; do
    kernel=$(field kernel "$line")
    name=${kernel%% w=*}
    w=$(sed -E 's/.* w=([0-9]+).*/\1/' <<< "$kernel")
    pad=$(sed -E 's/.*pad ([0-9.]+).*/\1/' <<< "$kernel")
    precision=${kernel##*, }
    batch=$(field batch_views_per_s "$line")
    [ "$batch" = "0.0" ] && batch="" || batch=$(printf "%.0f" "$batch")
    printf "| %s | %s | %s | %s | %.2f (%.2f–%.2f) | %.0f | %s | %s |\n" "$name" "$w" "$pad" \
      "$precision" "$(field fourier_ms_median "$line")" "$(field fourier_ms_p10 "$line")" \
      "$(field fourier_ms_p90 "$line")" "$(field views_per_s "$line")" "$batch" \
      "$(accuracy "$name" "$w" "$pad")"
  done < "$kernels"
  cat <<'TEXT'

## What the render loop does per view, and why it is fast

Profiled with `perf record` on `fvr bench`; each step below removed a measured cost.

- **Only what is needed is sampled**: the Hermitian half of the slice, only inside the
  volume's Nyquist box, at the period the data need (`docs/math.md`, "The period"): for the
  band-limited blob phantom the image's own size, 512 × 257 samples for every 512 × 512 view of
  256³ (twice the volume's side with its margin, 640² to 750², before 2026-12-16: 9.1 to 9.4 ms
  per view against 5.1 to 5.8 in runs side by side); real volumes cut at their borders keep
  the margin. The 2-D inverse transform is one FFTW complex-to-real plan per size, made once
  and reused.
- **Weights from polynomials**: each tap's weight is a Chebyshev-fitted polynomial in the
  sample's fractional position (degree 8 for float work, 12 for double), all taps at once in
  vectors, at the default kernels' degrees by Estrin's scheme (4 multiply-adds deep instead
  of Horner's 8 to 12; views 5 % faster, "The speed targets" below; the other degrees by
  Horner's, since each degree compiled doubles as code at every call site); at the widths compiled one by one the three axes' taps
  share one vector (15 of 16 lanes at width 5) and one polynomial, whose weights equal the
  per-axis ones of the other paths to the bit (`tests/gather_test.cpp`).
- **Inner loops templated on the kernel width** (runtime width dispatched once per view) and
  written with fixed-size SIMD vectors: each of the m² rows of a sample is one vector load and
  one fused multiply-add; the x weights are applied once at the end. The resampler is compiled
  for AVX-512, AVX2+FMA and baseline x86-64 and the CPU picks at load time.
- **The gathers in passes**: each run of a row is taken in chunks of 32 samples: the samples'
  grid coordinates, first taps and polynomial arguments eight at a time (vectors of doubles),
  then each sample's weights and first row, then the loads and multiply-adds alone into a
  buffer, then the samples' factors (centring phases, scale, face and filter weights) in a
  loop of their own ("The gathers in passes" and "Where a view's time goes" below); the
  Hartley path's pairs of gathers the same way.
- **Compiled widths** (`src/core/resample/width_dispatch.h`): a function per width for the widths the
  accuracy table and the kernels' defaults choose (1–8 and 10); widths 9 and 11–16, reached
  only by `--kernel-width`, share one that reads the width at run time on 16-lane vectors.
  Measured 2026-12-16 (192³ → 384², float, 2 threads, medians of 3 runs of 20 views): width 9
  16.5 ms against 21.3 ms compiled for it, 12: 22.0 against 19.5, 16: 35.1 against 35.4; the
  default width 5 unchanged. The three resampler files then compile in 250 s of CPU instead of
  750 s (the Hartley row also inlines its line code once instead of three times).
- **Memory**: the spectrum lives on 2 MiB transparent huge pages (without them the m² rows of a
  sample jump across pages); the rows of the next tile are prefetched at one sample in 3 × 3
  while a tile is gathered (the pattern is one the hardware prefetchers do not follow; the
  sample 8 ahead prefetched took 4.3 ms to 3.5 ms at 256³, the tile ahead another 12 %, "Rows
  asked for a tile ahead" below); the slice is walked in 32 × 32 tiles; Hermitian "ghost"
  columns remove all branches on the x index and y/z indices wrap without division.
- **No allocation per view**: per-thread slice and image buffers are kept; on this machine a
  first touch of fresh memory costs about 10 µs per 4 KiB page, so a 1 MiB buffer allocated per
  view would cost 2.5 ms.
- **Threads**: a persistent pool splits the tiles of one view over all cores; rendering several
  views at once, one per thread, measured slower (the threads then compete for cache), so the
  batch path renders views one after another, each with all threads.
TEXT
  if [ -n "$kept" ]; then
    echo
    printf '%s\n' "$kept"
  fi
} > docs/performance.md.tmp

# The plot: measured times and the operation-count models, log-log
if command -v gnuplot > /dev/null; then
  last=$(tail -n 1 "$dat")
  read -r nl fl rl <<< "$last"
  gnuplot <<GP
set terminal pngcairo size 720,480 font ",11"
set output "docs/images/scaling.png"
set logscale xy 2
set xlabel "N (volume N^3, image 2N x 2N)"
set ylabel "ms per view"
set key top left
set grid
m = 5; z = 0.5
fmodel(n) = $fl * (3*4*m**3*(n*(1+z))**2) / (3*4*m**3*($nl*(1+z))**2)
rmodel(n) = $rl * n**3 / $nl**3
plot "$dat" using 1:2 with linespoints lw 2 pt 7 title "fourier (measured)", \
     "$dat" using 1:3 with linespoints lw 2 pt 5 title "raysum (measured)", \
     fmodel(x) with lines dt 2 lc 1 title "3*4m^3(N(1+Z))^2 (paper)", \
     rmodel(x) with lines dt 2 lc 2 title "N^3 (ray casting)"
GP
else
  echo "gnuplot not found (apt-get install gnuplot-nox): plot not redrawn" >&2
fi
mv docs/performance.md.tmp docs/performance.md
rm -f "$dat"
echo "wrote docs/performance.md" >&2
