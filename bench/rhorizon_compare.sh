#!/usr/bin/env bash
# umbra against GRASS GIS r.horizon on the bundled DSMs (Debian grass-core, installed here).
#
#  1. Point mode: street-level points of the Gothenburg DSM (DSM - DEM < 0.5 m, outside the
#     building footprints), 1 deg step, whole DSM. r.horizon's azimuths (counter-clockwise from
#     east) are converted to compass azimuths in compare_horizons, which also scores both tools
#     against a fine-sampled reference of our own and bins the differences by the distance of
#     the masking obstacle.
#  2. Bulk: the whole raster, same step and max distance, wall-clock of both tools (best of 2
#     runs of r.horizon, of 5 of umbra): Gothenburg at 360 azimuths, Bilbao (1359 x 1359 @
#     2.5 m) at 8 azimuths.
#
# Usage: bench/rhorizon_compare.sh [build-dir] [points|bulk|all]   (results in bench/results/)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
part=${2:-all}
results=bench/results
mkdir -p "$results"
if ! command -v grass >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq grass-core
fi
[ -x /usr/bin/time ] || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq time
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DUMBRA_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j 2 >/dev/null
umbra=$build/umbra
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

dsm=data/gothenburg/DSM_KRbig.tif
# Max distance: the DSM diagonal, i.e. "to the edge" for both tools.
diag() { gdalinfo "$1" | awk -F'[(,)]' '/^Size is/{split($0,s," "); w=s[3]; h=s[4]} /^Pixel Size/{p=$2} END{printf "%.1f", sqrt(w*w+h*h)*p*1.0001}' | sed 's/ //g'; }
size_of() { gdalinfo "$1" | awk '/^Size is/{gsub(",","",$3); print $3*$4}'; }

if [ "$part" != bulk ]; then
echo "== point mode: $dsm"
"$build/bench/pick_street_points" "$dsm" data/gothenburg/DEM_KRbig.tif data/gothenburg/buildings.shp \
  -o "$work/points.csv" --every 12
maxd=$(diag "$dsm")
"$umbra" -q sem "$dsm" --points "$work/points.csv" --azimuth-step 1 --max-distance "$maxd" --json \
  > "$work/umbra_points.json"
mkdir -p "$work/rh"
cat > "$work/points.sh" <<INNER
set -e
r.in.gdal -o input=$(pwd)/$dsm output=dsm --quiet
g.region raster=dsm
tail -n +2 $work/points.csv | while IFS=, read -r id x y; do
  r.horizon -d elevation=dsm coordinates=\$x,\$y step=1 maxdistance=$maxd file=$work/rh/\$id.csv --quiet
done
INNER
grass --tmp-location "$dsm" --exec bash "$work/points.sh" >/dev/null 2>&1
"$build/bench/compare_horizons" --dsm "$dsm" --umbra "$work/umbra_points.json" --rhorizon "$work/rh" \
  --out "$results/gothenburg_points_diff.csv" | tee "$results/gothenburg_points.txt"
fi
[ "$part" = points ] && exit 0

bulk() {  # dsm step label
  local dsm=$1 step=$2 label=$3 maxd cells
  maxd=$(diag "$dsm")
  cells=$(size_of "$dsm")
  cat > "$work/bulk.sh" <<INNER
set -e
r.in.gdal -o input=$(pwd)/$dsm output=dsm --quiet
g.region raster=dsm
for run in 1 2; do
  start=\$(date +%s.%N)
  r.horizon -d elevation=dsm step=$step maxdistance=$maxd output=hor --quiet --overwrite
  end=\$(date +%s.%N)
  echo "\$start \$end" >> $work/rh_time
done
INNER
  rm -f "$work/rh_time"
  grass --tmp-location "$dsm" --exec bash "$work/bulk.sh" >/dev/null 2>&1
  local rh umbra_s
  rh=$(awk '{printf "%.2f\n", $2-$1}' "$work/rh_time" | sort -n | head -1)
  # Best of several runs for both tools (this machine is shared and noisy): r.horizon 2,
  # umbra 5, default method and --method sweep.
  umbra_time() {
    for _ in 1 2 3 4 5; do
      local t0 t1
      t0=$(date +%s.%N)
      "$umbra" -q sem "$dsm" --all --azimuth-step "$step" "$@" -o "$work/cube.tif"
      t1=$(date +%s.%N)
      echo "$t0 $t1" | awk '{printf "%.3f\n", $2-$1}'
    done | sort -n | head -1
  }
  umbra_s=$(umbra_time --max-distance "$maxd")
  local sweep_s
  sweep_s=$(umbra_time --method sweep)
  local azimuths
  azimuths=$(awk -v s="$step" 'BEGIN{printf "%d", 360/s}')
  rate() { awk -v c="$cells" -v a="$azimuths" -v t="$1" 'BEGIN{printf "%.2f", c*a/t/1e6}'; }
  ratio() { awk -v a="$rh" -v b="$1" 'BEGIN{printf "%.1f", a/b}'; }
  echo "| $label | $cells x $azimuths | $rh s ($(rate "$rh") M/s) | $umbra_s s ($(rate "$umbra_s") M/s) | **$(ratio "$umbra_s")x** | $sweep_s s | $(ratio "$sweep_s")x |"
}
echo "== bulk (wall-clock, whole raster, max distance = DSM diagonal)"
{
  echo "| DSM | cells x azimuths | r.horizon (1 thread) | umbra pyramid (default) | ratio | umbra --method sweep | ratio |"
  echo "|---|---|---|---|---|---|---|"
  bulk data/gothenburg/DSM_KRbig.tif 1 "Gothenburg 1 m"
  bulk data/bilbao/BDSM.tif 45 "Bilbao 2.5 m"
} | tee "$results/bulk.txt"
echo "machine: $(nproc) cores, $(lscpu | awk -F: '/Model name/{gsub(/^ +/,"",$2); print $2}'), $(date -u +%F)" | tee -a "$results/bulk.txt"
