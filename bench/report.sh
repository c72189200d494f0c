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
  echo "image at one voxel per pixel, random view directions, the default Gauss rule; per-view"
  echo "times are medians (p10–p90). The raysum (the spatial reference: trilinear, half-voxel"
  echo "steps, the same threads) and FFTW's inverse 2-D transform of the image's size alone (a"
  echo "yardstick: a Gauss view's own transform is of a grid at least twice the image per axis) are"
  echo "timed in the same run. Peak memory is the whole process's. The sections after the tables"
  echo "describe where a view's time goes, what it depends on and how to measure it."
  echo
  echo "The reference command and its JSON line:"
  echo
  echo '```'
  echo "fvr bench --phantom blobs --size-3d 256 --views 100 --size 512x512 --json"
  grep '"volume": "blobs phantom 256^3"' "$scaling" | head -n 1 || true
  echo '```'
  echo
  echo "## Per-view time against N (default settings: tolerance 1e-3, Kaiser–Bessel m = 5, padding 1.5, float)"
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
  echo "Gauss rule grows the same way: its nodes, m³ taps each, grow with the image's pixels. The"
  echo "one-off 3-D transform costs 6N³log₂N (the prepare column)."
  echo
  echo "## Kernels at N = 256 (512 × 512 image)"
  echo
  echo "Worst error: the largest of the blob, noise and real-volume columns of \`docs/accuracy.md\`"
  echo "for the same kernel, width and padding: the 3-D kernel's own error. Batch:"
  echo "\`Spectrum::project(views)\`, views one after another with all threads, as \`--orbit\`"
  echo "renders them; views per second over the whole batch. A kernel given explicitly leaves its"
  echo "own error as it is and integrates each view to 1e-6 (float), so its rows take more nodes"
  echo "than the last two, where a tolerance sets the kernel, the padding and the rule together"
  echo '(`--tolerance 1e-5`, then the default 1e-3; `docs/math.md`, "The view as a quadrature").'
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
