#!/usr/bin/env bash
# The road-side cuboid evaluation of docs/roadside.md: `umbra simulate` drives (10 m/s, 10 Hz,
# there and back, exact positions) along straight streets — two synthetic streets of known
# cuboids (north-south and east-west) and the straightest street with buildings on both sides of
# the bundled Gothenburg and Delft DSMs (bench/roadside_eval street) — in 10 passes 2 h 24 min
# apart over 2016-06-06; then `umbra roadside` on 1 and 10 passes with the simulator's states as
# the classes (perfect classification), with --diffraction-allowance 0 (the paper's rule) and 5
# (the simulator's diffraction limit), and with 5 / 10 / 20 % of the rows misclassified
# (bench/roadside_eval flip); scored per cell against the DSM (bench/roadside_eval score).
# Writes bench/results/roadside_eval.md.
#   bash scripts/roadside_eval.sh [build]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
umbra=$build/umbra
tool=$build/bench/roadside_eval
nav=data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=bench/results/roadside_eval.md
echo '{"position_sigma_open_m":0,"position_sigma_canyon_m":0}' >"$work/exact.json"
{
  echo "# Road-side cuboid evaluation (scripts/roadside_eval.sh, $(date -u +%Y-%m-%d), $(nproc) cores)"
  echo
  echo "Drives at 10 m/s, 10 Hz, there and back, exact positions; passes 2 h 24 min apart on 2016-06-06"
  echo "(BRDC, GPS + GLONASS + Galileo + BeiDou); cell 1 m, W1 15 m, H0 1.5 m. Truth per cell: the 90th"
  echo "percentile of DSM - DTM over the cell's strip (W0/2 to W0/2 + W1). Errors over the cells whose"
  echo "truth is a building (>= 3 m) and that some signal reached; an estimate of no building counts"
  echo "with the whole truth as its error."
  echo
  echo "| run | cells | reached | building cells | median abs error (m) | p80 abs error (m) | median signed error (m) | buildings found | false buildings |"
  echo "|---|---|---|---|---|---|---|---|---|"
} >"$out"

# simulate_passes LABEL DSM-ARGS... : 10 passes of the drive $work/wp.csv into $work/LABEL_K.csv
simulate_passes() {
  local label=$1 span=$2
  shift 2
  for k in 0 1 2 3 4 5 6 7 8 9; do
    local start end
    start=$(date -u -d "2016-06-06 00:00:00 UTC + $((k * 144)) min" +%Y-%m-%dT%H:%M:%S)
    end=$(date -u -d "2016-06-06 00:00:00 UTC + $((k * 144)) min + $span sec" +%Y-%m-%dT%H:%M:%S)
    "$umbra" -q simulate "$@" --nav "$nav" --walk "$work/wp.csv" --speed 10 --pause 0 --rate 0.1 \
      --time "$start" --until "$end" --config "$work/exact.json" --seed "$k" \
      -o "$work/${label}_$k.csv"
  done
}

# evaluate LABEL DSM DTM-OR-FLAT ROAD W0 CRS
evaluate() {
  local label=$1 dsm=$2 ground=$3 road=$4 w0=$5 crs=$6
  local truth=("$dsm" "$ground")
  [[ $ground == flat ]] && truth=("$dsm" - --ground-height 0)
  for allowance in 0 5; do
    for passes in 1 10; do
      local files=()
      for k in $(seq 0 $((passes - 1))); do files+=("$work/${label}_$k.csv"); done
      "$umbra" -q roadside "${files[@]}" --road "$road" --crs "$crs" --road-width "$w0" --depth 15 \
        --antenna-height 1.5 --diffraction-allowance "$allowance" --profile "$work/p.csv"
      "$tool" score "${truth[@]}" "$work/p.csv" --road "$road" --road-width "$w0" --depth 15 \
        --label "$label, $passes pass(es), allowance $allowance" >>"$out"
    done
    for percent in 5 10 20; do
      local files=()
      for k in 0 1 2 3 4 5 6 7 8 9; do
        "$tool" flip "$work/${label}_$k.csv" --fraction "0.$(printf %02d "$percent")" --seed "$k" \
          -o "$work/flip_$k.csv"
        files+=("$work/flip_$k.csv")
      done
      "$umbra" -q roadside "${files[@]}" --road "$road" --crs "$crs" --road-width "$w0" --depth 15 \
        --antenna-height 1.5 --diffraction-allowance "$allowance" --profile "$work/p.csv"
      "$tool" score "${truth[@]}" "$work/p.csv" --road "$road" --road-width "$w0" --depth 15 \
        --label "$label, 10 passes, allowance $allowance, $percent % misclassified" >>"$out"
    done
  done
}

for az in 0 90; do
  label="synthetic street at azimuth $az"
  road=$("$tool" synthetic --origin 147700,6398700 --azimuth "$az" -o "$work/s.geojson" \
    --waypoints "$work/wp.csv")
  simulate_passes "s$az" 28 --footprints "$work/s.geojson" --height-field height \
    --ground-height 0 --cell 0.5 --footprint-dsm "$work/s$az.tif"
  evaluate "s$az" "$work/s$az.tif" flat "$road" 20 EPSG:3007
  sed -i "s/| s$az,/| $label,/" "$out"
done

declare -A dsm dtm box crs
dsm[gothenburg]=data/gothenburg/DSM_KRbig.tif dtm[gothenburg]=data/gothenburg/DEM_KRbig.tif
box[gothenburg]=147725,6398562,147949,6398775 crs[gothenburg]=EPSG:3007
dsm[delft]=data/delft/dsm_0p5m.tif dtm[delft]=data/delft/dtm_0p5m.tif
box[delft]=84810,447415,85070,447640 crs[delft]=EPSG:28992
for city in gothenburg delft; do
  read -r road w0 az _ < <("$tool" street "${dsm[$city]}" "${dtm[$city]}" --box "${box[$city]}" \
    --length 100 --min-width 12 -o "$work/wp.csv")
  simulate_passes "$city" 20 "${dsm[$city]}"
  evaluate "$city" "${dsm[$city]}" "${dtm[$city]}" "$road" "$w0" "${crs[$city]}"
  sed -i "s/| $city,/| $city street $road (azimuth $az, W0 $w0 m),/" "$out"
done
cat "$out"
