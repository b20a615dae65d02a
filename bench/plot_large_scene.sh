#!/usr/bin/env bash
# Plots a disc_large_scene CSV like the paper's performance figure: against the frame number,
# integrate rate (frames per second of disc::mapper::integrate, a moving mean over a window),
# memory in use (device memory on CUDA, host RSS otherwise) and the map's instances and voxels.
#
#   bash bench/plot_large_scene.sh FILE.csv OUT.png ["title"] [window]
#
# Needs gnuplot (Debian's gnuplot-nox; installed with apt-get when missing).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 FILE.csv OUT.png [title] [window]" >&2
  exit 2
fi
csv=$1 png=$2 title=${3:-disc_large_scene} window=${4:-25}
[ -f "$csv" ] || { echo "$0: no such file: $csv" >&2; exit 1; }
if ! command -v gnuplot >/dev/null 2>&1; then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd=sudo
  $sudo_cmd apt-get install -y gnuplot-nox >/dev/null
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Columns by name, so a reordered CSV still plots.
awk -F, -v w="$window" -v out="$tmp" '
  NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  {
    f = $col["frame"]; ms[NR % w] = $col["integrate_ms"]; n = (NR - 1 < w) ? NR - 1 : w
    s = 0; for (k in ms) s += ms[k]
    if (n > 0 && s > 0) printf "%d %.4f %.3f\n", f, 1000.0 * n / s, 1000.0 / $col["integrate_ms"] > out "/fps"
    printf "%d %d %.4f\n", f, $col["instances"], $col["voxels"] / 1e6 > out "/map"
    dev = $col["device_used_mib"]; rss = $col["host_rss_mib"]
    if (dev != "") printf "%d %s\n", f, dev > out "/mem"
    else if (rss != "") printf "%d %s\n", f, rss > out "/mem"
    if (dev != "") label = "device memory in use (cudaMemGetInfo)"
  }
  END { print (label == "" ? "host RSS" : label) > out "/memlabel" }
' "$csv"
memlabel=$(cat "$tmp/memlabel")
gnuplot <<GP
set terminal pngcairo size 1000,900 font ",11" noenhanced
set output "$png"
set multiplot layout 3,1 title "$title"
set grid
set lmargin 10
set rmargin 10
set xrange [0:*]
set ylabel "integrate fps"
set logscale y
set key top right
plot "$tmp/fps" using 1:3 with points pt 7 ps 0.15 lc rgb "#aaaaaa" title "per frame", \
     "" using 1:2 with lines lw 2 lc rgb "#1f77b4" title "mean over $window frames"
unset logscale y
set ylabel "MiB"
plot "$tmp/mem" using 1:2 with lines lw 2 lc rgb "#d62728" title "$memlabel"
set key top left
set ylabel "instances"
set y2label "voxels (millions)"
set y2tics
set xlabel "frame"
plot "$tmp/map" using 1:2 with lines lw 2 lc rgb "#2ca02c" title "instances", \
     "" using 1:3 axes x1y2 with lines lw 2 lc rgb "#9467bd" title "map voxels"
unset multiplot
GP
echo "wrote $png"
