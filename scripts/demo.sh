#!/usr/bin/env bash
# The main job on the bundled real DSM (Gothenburg, 1 m lidar): installs the dependencies,
# builds Release, then runs bulk SEM at 360 azimuths with sky-view factor, renders the SVF and a
# skyplot, builds a voxel map from a simulated day of GNSS signals and compares its heights with
# the DSM's, runs seed 000's sampling study, and prints where the outputs are.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j 2 --target umbra   # only the tool; scripts/test.sh builds the rest
out=out/demo
mkdir -p "$out"
dsm=data/gothenburg/DSM_KRbig.tif
point=147830,6398690   # street level in the Kronenhuset block, EPSG:3007
build/umbra sem "$dsm" --all -o "$out/sem_cube.tif" --svf "$out/svf.tif" \
  --open-sky "$out/open_sky_15deg.tif" --cutoff 15
build/umbra convert "$out/svf.tif" "$out/svf.png" --colormap magma --label "sky-view factor"
build/umbra sem "$dsm" --point "$point" -o "$out/mask.csv" --skyplot "$out/skyplot.png"
build/umbra info "$out/sem_cube.tif"
# A voxel map from a simulated day of phone GNSS over the same DSM (random street receivers),
# its height raster beside the DSM's, and the per-footprint error table.
nav=data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx
build/umbra -q simulate "$dsm" --nav "$nav" --random 8000 --box 147720,6398557,147954,6398780 \
  --street data/gothenburg/DEM_KRbig.tif --time 2016-06-06T00:00:00 --until 2016-06-07T00:00:00 \
  -o "$out/day.csv"
build/umbra voxel "$out/day.csv" --like "$dsm" --origin auto -o "$out/voxel_map.ot" \
  --height-raster "$out/voxel_heights.tif" --height-png "$out/voxel_heights.png" \
  --footprints data/gothenburg/buildings.shp --footprint-heights "$out/voxel_footprints.geojson"
build/umbra convert "$dsm" "$out/dsm.png" --min -1 --max 64 --label "DSM height (m)"
build/umbra voxel "$out/day.csv" --like "$dsm" --origin auto --update octomap \
  --height-raster "$out/voxel_heights_octomap.tif"
cmake --build build -j 2 --target voxel_eval >/dev/null
echo "voxel heights against the DSM, $(($(wc -l <"$out/day.csv") - 1)) simulated observations:"
echo "| update rule | median roof error | p90 roof error | LOD1 voxel precision | recall |"
echo "|---|---|---|---|---|"
for rule in noisy-or octomap; do
  suffix=$([ "$rule" = octomap ] && echo _octomap || true)
  build/bench/voxel_eval --heights "$out/voxel_heights$suffix.tif" --dsm "$dsm" \
    --dtm data/gothenburg/DEM_KRbig.tif --footprints data/gothenburg/buildings.shp \
    --markdown-row "$rule"
done
# Seed 000's sampling study (Table 3, eq. 6, Fig. 15-16) on the bundled multi-GNSS nav file.
build/umbra sampling study --out-dir "$out/sampling-study"
echo
echo "umbra demo outputs in $(pwd)/$out:"
echo "  sem_cube.tif        SEM cube, 360 bands (band k = azimuth k deg), uint8 0.5 deg steps"
echo "  svf.tif, svf.png    sky-view factor (GeoTIFF for QGIS, PNG with legend)"
echo "  open_sky_15deg.tif  share of azimuths whose mask is below 15 deg"
echo "  mask.csv            the mask at $point, one row per azimuth"
echo "  skyplot.png         skyplot of that mask (seed 003 Fig. 6 style)"
echo "  sampling-study/     seed 000 Fig. 16 and Fig. 15 as PNG and CSV (report printed above)"
echo "  day.csv             a simulated day of observations over the DSM (with truth labels)"
echo "  voxel_map.ot        the noisy-or occupancy map (OctoMap .ot, map frame: origin in the log)"
echo "  voxel_heights.tif   its height raster (height, band, rays / LOS / blocked per column)"
echo "  voxel_heights.png, dsm.png   the voxel map's heights beside the DSM's, same scale"
echo "  voxel_footprints.geojson     every building footprint with height_m, band and rays"
