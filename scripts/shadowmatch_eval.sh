#!/usr/bin/env bash
# The shadow-matching evaluation of docs/shadowmatch.md: `umbra simulate` over the bundled
# Gothenburg and Delft DSMs, static street receivers (10 min at 1 Hz) and walking loops through
# the streets (bench/street_loop, 20 min at 1.2 m/s), reported fixes with 2 / 5 / 10 m error
# (correlated over 30 s), then `umbra shadowmatch` with its defaults, scored by bench/shadow_eval
# against the truth (cross-street = across the direction of travel). Writes
# bench/results/shadowmatch_eval.md.
#   bash scripts/shadowmatch_eval.sh [build]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
umbra=$build/umbra
nav=data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=bench/results/shadowmatch_eval.md
declare -A dsm dtm box fp
dsm[gothenburg]=data/gothenburg/DSM_KRbig.tif dtm[gothenburg]=data/gothenburg/DEM_KRbig.tif
box[gothenburg]=147740,6398577,147934,6398760 fp[gothenburg]=data/gothenburg/buildings.shp
dsm[delft]=data/delft/dsm_0p5m.tif dtm[delft]=data/delft/dtm_0p5m.tif
box[delft]=84828,447432,85052,447622 fp[delft]=data/delft/bgt_footprints.geojson
{
  echo "# Shadow-matching evaluation (scripts/shadowmatch_eval.sh, $(date -u +%Y-%m-%d), $(nproc) cores)"
  echo
  echo "BRDC 2016-06-06 11:00 UTC; \`umbra shadowmatch\` defaults (1 m grid, 100 m search, probabilistic"
  echo "score, posterior-weighted mean of the top 10). Errors in metres against the simulator's truth;"
  echo "cross = across the direction of travel (walks only); right side: the fix / estimate on the truth's side"
  echo "of the street's centre line (half-way between the building walls across the direction of travel;"
  echo "epochs with the truth within 1 m of it left out)."
  echo
  echo "| run | epochs | fix median / p80 | estimate median / p80 | fix cross median | estimate abs cross median | fix cross <= 3 m | estimate cross <= 3 m | estimate abs along median | right side of the street: fix / estimate (epochs) |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
} >"$out"
for city in gothenburg delft; do
  "$build/bench/pick_street_points" "${dsm[$city]}" "${dtm[$city]}" "${fp[$city]}" --every 40 \
    --margin 40 -o "$work/pts.csv" >/dev/null
  for seed in 1 2 3; do
    "$build/bench/street_loop" "${dsm[$city]}" "${dtm[$city]}" --box "${box[$city]}" \
      --segments 20 --seed "$seed" -o "$work/loop$seed.csv" >/dev/null
  done
  for sigma in 2 5 10; do
    echo "{\"position_sigma_open_m\":$sigma,\"position_sigma_canyon_m\":$sigma,\"position_correlation_s\":30}" >"$work/e.json"
    "$umbra" -q simulate "${dsm[$city]}" --nav "$nav" --static "$work/pts.csv" \
      --time 2016-06-06T11:00:00 --until 2016-06-06T11:10:00 --config "$work/e.json" --seed 5 \
      -o "$work/static.csv"
    "$umbra" -q shadowmatch "${dsm[$city]}" "$work/static.csv" --dtm "${dtm[$city]}" -o "$work/t.csv"
    "$build/bench/shadow_eval" "${dsm[$city]}" "$work/static.csv" "$work/t.csv" \
      --label "$city static $(($(wc -l <"$work/pts.csv") - 1)) receivers, ${sigma} m" >>"$out"
    for seed in 1 2 3; do
      "$umbra" -q simulate "${dsm[$city]}" --nav "$nav" --walk "$work/loop$seed.csv" --speed 1.2 \
        --time 2016-06-06T11:00:00 --until 2016-06-06T11:20:00 --config "$work/e.json" \
        --seed "$seed" -o "$work/walk$seed.csv"
    done
    # The three walks as one table, receivers kept apart.
    { head -1 "$work/walk1.csv"; for seed in 1 2 3; do tail -n +2 "$work/walk$seed.csv" | sed "s/,[^,]*\$/,walk$seed/"; done; } >"$work/walks.csv"
    "$umbra" -q shadowmatch "${dsm[$city]}" "$work/walks.csv" --dtm "${dtm[$city]}" -o "$work/t.csv"
    "$build/bench/shadow_eval" "${dsm[$city]}" "$work/walks.csv" "$work/t.csv" --dtm "${dtm[$city]}" \
      --label "$city 3 walks, ${sigma} m" >>"$out"
    if [ "$sigma" = 5 ]; then
      # The simple binary score beside the probabilistic one, and the fix left out as evidence.
      "$umbra" -q shadowmatch "${dsm[$city]}" "$work/walks.csv" --dtm "${dtm[$city]}" --score binary \
        -o "$work/t.csv"
      "$build/bench/shadow_eval" "${dsm[$city]}" "$work/walks.csv" "$work/t.csv" --dtm "${dtm[$city]}" \
        --label "$city 3 walks, ${sigma} m, --score binary" >>"$out"
      "$umbra" -q shadowmatch "${dsm[$city]}" "$work/walks.csv" --dtm "${dtm[$city]}" --fix-sigma 0 \
        -o "$work/t.csv"
      "$build/bench/shadow_eval" "${dsm[$city]}" "$work/walks.csv" "$work/t.csv" --dtm "${dtm[$city]}" \
        --label "$city 3 walks, ${sigma} m, --fix-sigma 0" >>"$out"
    fi
  done
done
cat "$out"
