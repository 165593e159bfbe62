#!/usr/bin/env bash
# The voxel evaluation of docs/voxel.md: observations simulated over the bundled Gothenburg and
# Delft DSMs (random street receivers over a day, or ten walkers each on its own out-and-back
# street loop from bench/street_loop, starting in its own tenth of the box, over the same day; 0 / 2 / 5 m reported-position error), a map
# from each with both update rules, scored by bench/voxel_eval against the DSM (per-footprint
# roof = 90th percentile of the DSM inside it; voxel precision / recall of the LOD1 columns);
# then the error against the number of observations. Writes bench/results/voxel_eval.md.
# With --sigma-sweep instead: Delft with 200 000 epochs at 0 / 0.5 / 1 / 2 m of position error,
# the default sensor model and one whose LOS evidence is capped (logistic_upper 0.85), and how
# many of the small footprints (25 columns or fewer) are off by more than 3 m; writes
# bench/results/voxel_sigma_sweep.md.
#   bash scripts/voxel_eval.sh [build] [--sigma-sweep]
set -euo pipefail
cd "$(dirname "$0")/.."
build=build
sweep=0
for arg in "$@"; do
  if [ "$arg" = --sigma-sweep ]; then sweep=1; else build=$arg; fi
done
umbra=$build/umbra
eval_bin=$build/bench/voxel_eval
nav=data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=bench/results/voxel_eval.md

declare -A dsm dtm fp box
dsm[gothenburg]=data/gothenburg/DSM_KRbig.tif
dtm[gothenburg]=data/gothenburg/DEM_KRbig.tif
fp[gothenburg]=data/gothenburg/buildings.shp
box[gothenburg]=147720,6398557,147954,6398780
dsm[delft]=data/delft/dsm_0p5m.tif
dtm[delft]=data/delft/dtm_0p5m.tif
fp[delft]=data/delft/bgt_footprints.geojson
box[delft]=84808,447412,85072,447642

simulate() {  # site epochs sigma output
  echo "{\"position_sigma_open_m\":$3,\"position_sigma_canyon_m\":$3}" >"$work/sigma.json"
  "$umbra" -q simulate "${dsm[$1]}" --nav "$nav" --random "$2" --box "${box[$1]}" \
    --street "${dtm[$1]}" --time 2016-06-06T00:00:00 --until 2016-06-07T00:00:00 \
    --config "$work/sigma.json" --seed 11 -o "$4"
}
walks() {  # site epochs sigma output: ten walkers, epochs/10 each, spread over the day
  echo "{\"position_sigma_open_m\":$3,\"position_sigma_canyon_m\":$3}" >"$work/sigma.json"
  local rate i
  rate=$(python3 -c "print(86400 * 10 / $2)")
  for i in 1 2 3 4 5 6 7 8 9 10; do
    "$build/bench/street_loop" "${dsm[$1]}" "${dtm[$1]}" --box "${box[$1]}" --seed "$i" \
      --region "$((i - 1))/10" --segments 30 -o "$work/loop.csv" 2>/dev/null
    "$umbra" -q simulate "${dsm[$1]}" --nav "$nav" --walk "$work/loop.csv" --rate "$rate" \
      --time 2016-06-06T00:00:00 --until 2016-06-07T00:00:00 \
      --config "$work/sigma.json" --seed $((11 + i)) -o "$work/walk$i.csv"
  done
  # One table: the header once, every walker's rows after it.
  { cat "$work/walk1.csv"; for i in 2 3 4 5 6 7 8 9 10; do tail -n +2 "$work/walk$i.csv"; done; } >"$4"
}
score() {  # site observations rule [sensor config] -> "median p90 bias precision recall open footprints small_off seconds"
  local start end config=()
  [ $# -ge 4 ] && config=(--config "$4")
  start=$(date +%s.%N)
  "$umbra" -q voxel "$2" --like "${dsm[$1]}" --origin auto --resolution 1 --update "$3" \
    --height-raster "$work/h.tif" "${config[@]}"
  end=$(date +%s.%N)
  "$eval_bin" --heights "$work/h.tif" --dsm "${dsm[$1]}" --dtm "${dtm[$1]}" --footprints "${fp[$1]}" |
    python3 -c "import json,sys; d=json.load(sys.stdin); print('%.2f %.2f %+.2f %.2f %.2f %.2f %d %d' % (d['roof_error_median_abs_m'], d['roof_error_p90_abs_m'], d['roof_error_median_m'], d['voxel_precision'], d['voxel_recall'], d['open_columns_raised_share'], d['footprints_scored'], d['small_footprints_far_off']))" |
    sed "s/\$/ $(python3 -c "print('%.1f' % ($end - $start))")/"
}

if [ "$sweep" = 1 ]; then
  out=bench/results/voxel_sigma_sweep.md
  echo '{"logistic_upper": 0.85}' >"$work/capped.json"
  {
    echo "# Voxel map against position error (scripts/voxel_eval.sh --sigma-sweep, $(date -u +%Y-%m-%d), $(nproc) cores)"
    echo
    echo "Delft, 200 000 random street epochs over 24 h (BRDC 2016-06-06), 1 m voxels, noisy-or with the"
    echo "default sensor model, and with its LOS evidence capped (logistic_upper 0.85 in --config: a free"
    echo "signal's log ratio at most 1.73). Small footprints = the scored ones of 25 columns (m2) or fewer."
    echo
    echo "| position error | observations | sensor model | median abs error m | p90 abs error m | median error m | voxel precision | voxel recall | open ground raised | footprints | small footprints off > 3 m | seconds |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
  } >"$out"
  for sigma in 0 0.5 1 2; do
    simulate delft 200000 "$sigma" "$work/obs.csv"
    n=$(($(wc -l <"$work/obs.csv") - 1))
    for model in default capped; do
      config=()
      [ "$model" = capped ] && config=("$work/capped.json")
      read -r med p90 bias prec rec open count small secs <<<"$(score delft "$work/obs.csv" noisy-or "${config[@]}")"
      echo "| $sigma m | $n | $model | $med | $p90 | $bias | $prec | $rec | $open | $count | $small | $secs |" >>"$out"
    done
  done
  cat "$out"
  exit 0
fi
{
  echo "# Voxel evaluation (scripts/voxel_eval.sh, $(date -u +%Y-%m-%d), $(nproc) cores)"
  echo
  echo "Random street receivers (20 000 epochs at random times and street cells), or ten walkers on their own out-and-back street loops (2 000 epochs each, spread over the day), over 24 h of GPS+Galileo+... (BRDC 2016-06-06), 1 m voxels,"
  echo "default sensor model and noisy-or settings. Roof error = per-footprint median of the voxel columns"
  echo "inside it minus the 90th percentile of the DSM inside it (footprints >= 2.5 m above the terrain)."
  echo "Open ground raised = share of the columns where the DSM lies within 0.5 m of the terrain that the map puts more than 2 m above it."
  echo
  echo "| site | receivers | position error | observations | rule | median abs error m | p90 abs error m | median error m | voxel precision | voxel recall | open ground raised | footprints | seconds |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} >"$out"
for site in gothenburg delft; do
  for receivers in random walks; do
    for sigma in 0 2 5; do
      if [ "$receivers" = random ]; then
        simulate "$site" 20000 "$sigma" "$work/obs.csv"
      else
        walks "$site" 20000 "$sigma" "$work/obs.csv"
      fi
      n=$(($(wc -l <"$work/obs.csv") - 1))
      for rule in noisy-or octomap; do
        read -r med p90 bias prec rec open count _ secs <<<"$(score "$site" "$work/obs.csv" "$rule")"
        echo "| $site | $receivers | $sigma m | $n | $rule | $med | $p90 | $bias | $prec | $rec | $open | $count | $secs |" >>"$out"
      done
    done
  done
done
{
  echo
  echo "Error against the number of observations (Delft, 2 m position error, noisy-or):"
  echo
  echo "| epochs | observations | median abs error m | p90 abs error m | median error m | voxel precision | voxel recall | open ground raised | seconds |"
  echo "|---|---|---|---|---|---|---|---|---|"
} >>"$out"
for epochs in 50 500 5000 50000 500000; do
  simulate delft "$epochs" 2 "$work/obs.csv"
  n=$(($(wc -l <"$work/obs.csv") - 1))
  read -r med p90 bias prec rec open count _ secs <<<"$(score delft "$work/obs.csv" noisy-or)"
  echo "| $epochs | $n | $med | $p90 | $bias | $prec | $rec | $open | $secs |" >>"$out"
done
cat "$out"
