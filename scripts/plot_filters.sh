#!/usr/bin/env bash
# Draws the filter figures of docs/filters.md with gnuplot (apt-get install gnuplot-nox) from
# the data the filter tools write:
#   docs/images/filters.png      error against filter width (the paper's figure 10)
#   docs/images/pocs_filter.png  the 3-tap POCS filter for 100% padding and its spatial response
# Usage: scripts/plot_filters.sh [BUILD_DIR]   (default: build)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
command -v gnuplot > /dev/null || { echo "plot_filters: needs gnuplot (apt-get install gnuplot-nox)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Figure 10: one curve per data block; solid for premultiplied filters, dashed without.
"$build/filter_report" -o "$tmp/table.md" --data "$tmp/curves.dat"
plots=()
i=0
while IFS= read -r title; do
  style="lw 2"
  [[ $title == *"no premult"* ]] && style="dt 2"
  plots+=("'$tmp/curves.dat' index $i with linespoints $style title '$title'")
  i=$((i + 1))
done < <(sed -n 's/^# //p' "$tmp/curves.dat")
joined=$(IFS=,; echo "${plots[*]}")
gnuplot <<GP
set terminal pngcairo size 900,640 font ',11'
set output 'docs/images/filters.png'
set logscale y
set format y '%g'
set grid
set xlabel 'filter width m (m^3 taps)'
set ylabel 'max error, 8-bit grey levels'
set key outside bottom center horizontal maxrows 4 font ',9'
set arrow from graph 0, first 1 to graph 1, first 1 nohead dt 2
plot $joined
GP

# Figures 8 and 9: the POCS filter and its spatial response; the dashed line is the edge of the
# data cube, the dotted one where its first copy begins.
"$build/fvr" filter design --method pocs --width 3 --pad 1 -o "$tmp/pocs3.json"
"$build/filter_report" --filter "$tmp/pocs3.json" --data "$tmp/pocs3.dat"
gnuplot <<GP
set terminal pngcairo size 900,640 font ',11'
set output 'docs/images/pocs_filter.png'
set multiplot layout 1,2 title 'pocs filter, width 3, padding 1'
set grid
set xlabel 'offset (spectrum samples)'
plot '$tmp/pocs3.dat' index 0 with lines lw 2 title 'filter K(u)'
set xlabel 'position (cycles per padded sample)'
set logscale y
set arrow from 0.25, graph 0 to 0.25, graph 1 nohead dt 2
set arrow from 0.75, graph 0 to 0.75, graph 1 nohead dt 3
plot '$tmp/pocs3.dat' index 1 with lines lw 2 title '|spatial response|'
unset multiplot
GP
echo "plot_filters: wrote docs/images/filters.png and docs/images/pocs_filter.png"
