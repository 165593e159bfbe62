#!/usr/bin/env bash
# Peak memory of bulk SEM is bounded by the tile (plus its halo of --max-distance), not by the
# DSM: the bundled Bilbao DSM and a DSM with 4x its cells (2 x 2 copies of it side by side, same
# cell size) are run with the same settings and their peak resident memory compared.
# Usage: bench/memory_bound.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
[ -x /usr/bin/time ] || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq time
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
read -r x0 y1 <<<"$(gdalinfo data/bilbao/BDSM.tif | awk -F'[(,)]' '/^Upper Left/{print $2, $3}')"
read -r x1 y0 <<<"$(gdalinfo data/bilbao/BDSM.tif | awk -F'[(,)]' '/^Lower Right/{print $2, $3}')"
w=$(awk -v a="$x0" -v b="$x1" 'BEGIN{print b-a}')
h=$(awk -v a="$y0" -v b="$y1" 'BEGIN{print b-a}')
for i in 0 1; do for j in 0 1; do
  gdal_translate -q -a_ullr "$(awk -v a="$x0" -v w="$w" -v i="$i" 'BEGIN{print a+i*w}')" \
    "$(awk -v a="$y1" -v h="$h" -v j="$j" 'BEGIN{print a-j*h}')" \
    "$(awk -v a="$x0" -v w="$w" -v i="$i" 'BEGIN{print a+(i+1)*w}')" \
    "$(awk -v a="$y1" -v h="$h" -v j="$j" 'BEGIN{print a-(j+1)*h}')" \
    data/bilbao/BDSM.tif "$work/part_$i$j.tif"
done; done
gdalbuildvrt -q "$work/bilbao_4x.vrt" "$work"/part_*.tif
gdal_translate -q -co TILED=YES -co COMPRESS=DEFLATE "$work/bilbao_4x.vrt" "$work/bilbao_4x.tif"
run() {
  /usr/bin/time -f "%M" -o "$work/rss" "$build/umbra" -q sem "$1" --all --azimuth-step 10 \
    --max-distance 150 -o "$work/cube.tif" --svf "$work/svf.tif"
  echo "$(gdalinfo "$1" | awk '/^Size is/{print $3 $4}' | tr ',' 'x') cells: peak RSS $(awk '{printf "%.0f", $1/1024}' "$work/rss") MiB, cube $(du -m "$work/cube.tif" | cut -f1) MiB"
}
echo "bulk SEM, 36 azimuths, --max-distance 150 m, 128-cell tiles (the default):"
run data/bilbao/BDSM.tif
run "$work/bilbao_4x.tif"
