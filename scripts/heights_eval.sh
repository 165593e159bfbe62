#!/usr/bin/env bash
# The building-height evaluation of docs/heights.md: observations simulated with `umbra simulate`
# over the bundled Delft DSM (random street receivers over a day; 0 / 2 / 5 m reported-position
# error), heights of the 160 BGT footprints by every method (`umbra heights --method
# all,voxel,joint`: the five signal-strength methods, the voxel baseline and the joint fit, told
# the simulation's position sigma), scored by bench/heights_eval against
# the DSM (truth: 90th percentile of the DSM inside each footprint minus the DTM's median
# there). Writes bench/results/heights_eval.md.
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
  "$umbra" -q heights "$work/obs.csv" "$fp" --method all,voxel,joint --position-sigma "$sigma" \
    --dtm "$dtm" --bootstrap 0 -o "$work/h.csv"
  end=$(date +%s.%N)
  echo "sigma $sigma: $(($(wc -l <"$work/obs.csv") - 1)) observations, heights in $(python3 -c "print('%.1f' % ($end - $start))") s" >&2
  "$build/bench/heights_eval" --label "$sigma m" --heights "$work/h.csv" --footprints "$fp" --dsm "$dsm" --dtm "$dtm" >>"$out"
done
# Walking loops (the paper's protocol: a pedestrian circling the blocks): three street loops per
# city from bench/street_loop, each walked 12 h at 1.2 m/s with an epoch every 2 s, all in one
# table; 0 / 2 / 5 m position error. Then the error against the number of contributing signals
# (the paper's Fig. 12) for the Delft walks at 2 m.
declare -A wdsm wdtm wfp wbox
wdsm[delft]=$dsm wdtm[delft]=$dtm wfp[delft]=$fp wbox[delft]=84828,447432,85052,447622
wdsm[gothenburg]=data/gothenburg/DSM_KRbig.tif wdtm[gothenburg]=data/gothenburg/DEM_KRbig.tif
wfp[gothenburg]=data/gothenburg/buildings.shp wbox[gothenburg]=147740,6398577,147934,6398760
{
  echo
  echo "Walking loops: 3 street loops per city (bench/street_loop), each 12 h at 1.2 m/s, an epoch every 2 s."
  echo
  echo "| city, position error | method | median abs error m | p90 abs error m | median error m | footprints | no height |"
  echo "|---|---|---|---|---|---|---|"
} >>"$out"
for city in delft gothenburg; do
  for seed in 1 2 3; do
    "$build/bench/street_loop" "${wdsm[$city]}" "${wdtm[$city]}" --box "${wbox[$city]}" \
      --segments 20 --seed "$seed" -o "$work/loop$seed.csv" >/dev/null
  done
  for sigma in 0 2 5; do
    echo "{\"position_sigma_open_m\":$sigma,\"position_sigma_canyon_m\":$sigma}" >"$work/sigma.json"
    for seed in 1 2 3; do
      "$umbra" -q simulate "${wdsm[$city]}" --nav "$nav" --walk "$work/loop$seed.csv" --speed 1.2 \
        --time 2016-06-06T06:00:00 --until 2016-06-06T18:00:00 --rate 2 \
        --config "$work/sigma.json" --seed "$seed" -o "$work/walk$seed.csv"
    done
    { head -1 "$work/walk1.csv"; for seed in 1 2 3; do tail -n +2 "$work/walk$seed.csv"; done; } >"$work/walks.csv"
    "$umbra" -q heights "$work/walks.csv" "${wfp[$city]}" --method all,voxel,joint \
      --position-sigma "$sigma" --dtm "${wdtm[$city]}" --bootstrap 0 -o "$work/h.csv" 2>/dev/null
    "$build/bench/heights_eval" --label "$city walks, $sigma m" --heights "$work/h.csv" \
      --footprints "${wfp[$city]}" --dsm "${wdsm[$city]}" --dtm "${wdtm[$city]}" >>"$out"
    if [ "$city" = delft ] && [ "$sigma" = 2 ]; then cp "$work/h.csv" "$work/h_delft_2.csv"; fi
  done
done
{
  echo
  echo "Error against the contributing signals (Delft walks, 2 m):"
  echo
  echo "| run, signals | method | median abs error m | p90 abs error m | median error m | footprints | no height |"
  echo "|---|---|---|---|---|---|---|"
  "$build/bench/heights_eval" --label "delft walks, 2 m" --heights "$work/h_delft_2.csv" \
    --footprints "$fp" --dsm "$dsm" --dtm "$dtm" --by-signals
} >>"$out"
cat "$out"
