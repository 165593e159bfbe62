#!/usr/bin/env bash
# The building-height evaluation of docs/heights.md: observations simulated with `umbra simulate`
# over the bundled Delft DSM (random street receivers over a day; 0 / 2 / 5 m reported-position
# error), heights of the 160 BGT footprints by every method (`umbra heights --method all`), scored
# by bench/heights_eval against the DSM (truth: 90th percentile of the DSM inside each footprint
# minus the DTM's median there). Writes bench/results/heights_eval.md.
#   bash scripts/heights_eval.sh [build] [epochs]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
epochs=${2:-20000}
umbra=$build/umbra
nav=data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=bench/results/heights_eval.md
dsm=data/delft/dsm_0p5m.tif dtm=data/delft/dtm_0p5m.tif fp=data/delft/bgt_footprints.geojson
{
  echo "# Building-height evaluation (scripts/heights_eval.sh, $(date -u +%Y-%m-%d), $(nproc) cores)"
  echo
  echo "Delft, $epochs random street epochs over 24 h (BRDC 2016-06-06), default settings, no bootstrap."
  echo
  echo "| position error | method | median abs error m | p90 abs error m | median error m | footprints | no height |"
  echo "|---|---|---|---|---|---|---|"
} >"$out"
for sigma in 0 2 5; do
  echo "{\"position_sigma_open_m\":$sigma,\"position_sigma_canyon_m\":$sigma}" >"$work/sigma.json"
  "$umbra" -q simulate "$dsm" --nav "$nav" --random "$epochs" --box 84808,447412,85072,447642 \
    --street "$dtm" --time 2016-06-06T00:00:00 --until 2016-06-07T00:00:00 \
    --config "$work/sigma.json" --seed 11 -o "$work/obs.csv"
  start=$(date +%s.%N)
  "$umbra" -q heights "$work/obs.csv" "$fp" --method all --dtm "$dtm" --bootstrap 0 -o "$work/h.csv"
  end=$(date +%s.%N)
  echo "sigma $sigma: $(($(wc -l <"$work/obs.csv") - 1)) observations, heights in $(python3 -c "print('%.1f' % ($end - $start))") s" >&2
  "$build/bench/heights_eval" --label "$sigma m" --heights "$work/h.csv" --footprints "$fp" --dsm "$dsm" --dtm "$dtm" >>"$out"
done
cat "$out"
