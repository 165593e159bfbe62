#!/usr/bin/env bash
# The building-height timing of docs/heights.md through the shipped binary: EPOCHS random street
# epochs simulated over the bundled Delft DSM (2 m position error; 45 000 epochs give about 10^6
# observations), then `umbra heights` for the 160 BGT footprints — the default (edge, 20
# bootstrap replicates), every method without and with the bootstrap, the voxel baseline, the
# joint fit (without and with the position mixture, and without its clutter map), and the
# default on one thread against two. Wall time and peak RSS per run (/usr/bin/time), the rows and
# footprints with a height. Appends rows to bench/results/heights_timing.md.
#   bash bench/heights_timing.sh [EPOCHS] [build]
set -euo pipefail
cd "$(dirname "$0")/.."
epochs=${1:-45000}
build=${2:-build}
umbra=$build/umbra
nav=data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx
dsm=data/delft/dsm_0p5m.tif dtm=data/delft/dtm_0p5m.tif fp=data/delft/bgt_footprints.geojson
work=$(mktemp -d "${TMPDIR:-/tmp}/umbra-heights.XXXXXX")
trap 'rm -rf "$work"' EXIT
out=bench/results/heights_timing.md

echo '{"position_sigma_open_m":2,"position_sigma_canyon_m":2}' >"$work/sigma.json"
"$umbra" -q simulate "$dsm" --nav "$nav" --random "$epochs" --box 84808,447412,85072,447642 \
  --street "$dtm" --time 2016-06-06T00:00:00 --until 2016-06-07T00:00:00 \
  --config "$work/sigma.json" --seed 11 -o "$work/obs.csv"
rows=$(($(wc -l <"$work/obs.csv") - 1))
[ -f "$out" ] || {
  echo "# Building-height timing (bench/heights_timing.sh)"
  echo
  echo "| date | cores | observations | footprints | run | seconds | peak RSS | footprints with a height |"
  echo "|---|---|---|---|---|---|---|---|"
} >"$out"
run() {  # label umbra-flags... (after the global ones) -- heights flags...
  local label=$1 threads=$2
  shift 2
  /usr/bin/time -f "%e %M" -o "$work/time" "$umbra" -q --threads "$threads" heights \
    "$work/obs.csv" "$fp" --dtm "$dtm" "$@" -o "$work/h.csv" 2>/dev/null
  read -r secs kb <"$work/time"
  local method got
  method=$(sed -n 2p "$work/h.csv" | cut -d, -f2)
  got=$(awk -F, -v m="$method" 'NR > 1 && $2 == m && $3 != "" {n++} END {print n + 0}' "$work/h.csv")
  echo "| $(date -u +%Y-%m-%d) | $(nproc) | $rows | 160 | $label | $secs | $((kb / 1024)) MiB | $got ($method) |" >>"$out"
  echo "$secs"
}
two=$(run "default (edge, bootstrap 20), 2 threads" 2)
one=$(run "default (edge, bootstrap 20), 1 thread" 1)
run "all six methods, no bootstrap, 2 threads" 2 --method all --bootstrap 0 >/dev/null
run "all six methods, bootstrap 20, 2 threads" 2 --method all >/dev/null
run "voxel baseline (1 m voxels), 2 threads" 2 --method voxel --bootstrap 0 >/dev/null
run "joint, reported positions taken as true, 2 threads" 2 --method joint --bootstrap 0 >/dev/null
run "joint, --position-sigma 2 (16 candidates), 2 threads" 2 --method joint --position-sigma 2 --bootstrap 0 >/dev/null
run "joint, --position-sigma 2, --clutter elevation (no voxel map), 2 threads" 2 --method joint --position-sigma 2 --clutter elevation --bootstrap 0 >/dev/null
echo "| $(date -u +%Y-%m-%d) | $(nproc) | $rows | 160 | default: 1 thread / 2 threads | $(python3 -c "print('%.2fx' % ($one / $two))") | | |" >>"$out"
tail -n 6 "$out"
