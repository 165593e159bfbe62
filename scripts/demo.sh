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
# Building heights from a simulated 12 h walk around the blocks (seed 000, `umbra heights`): every
# method's error against the DSM, and one footprint's composite image (Fig. 8).
cmake --build build -j 2 --target street_loop heights_eval shadow_eval >/dev/null
dtm=data/gothenburg/DEM_KRbig.tif
build/bench/street_loop "$dsm" "$dtm" --box 147740,6398577,147934,6398760 --segments 20 --seed 1 \
  -o "$out/walk_loop.csv" >/dev/null
echo '{"position_sigma_open_m": 2, "position_sigma_canyon_m": 2}' >"$out/walk_2m.json"
build/umbra -q simulate "$dsm" --nav "$nav" --walk "$out/walk_loop.csv" --speed 1.2 \
  --time 2016-06-06T06:00:00 --until 2016-06-06T18:00:00 --rate 2 --config "$out/walk_2m.json" \
  --seed 1 -o "$out/walk.csv"
rm -rf "$out/heights"
build/umbra -q heights "$out/walk.csv" data/gothenburg/buildings.shp --method all --dtm "$dtm" \
  --bootstrap 0 --plots "$out/heights" --max-plots 1 -o "$out/heights.csv"
echo
echo "building heights from the walk ($(($(wc -l <"$out/walk.csv") - 1)) observations, 2 m position error) against the DSM:"
echo "| run | method | median abs error m | p90 abs error m | median error m | footprints | no height |"
echo "|---|---|---|---|---|---|---|"
build/bench/heights_eval --label walk --heights "$out/heights.csv" \
  --footprints data/gothenburg/buildings.shp --dsm "$dsm" --dtm "$dtm"
# Shadow matching (seed 001) on 20 min of the same loop with a 5 m, 30 s-correlated fix error.
echo '{"position_sigma_open_m": 5, "position_sigma_canyon_m": 5, "position_correlation_s": 30}' \
  >"$out/walk_5m.json"
build/umbra -q simulate "$dsm" --nav "$nav" --walk "$out/walk_loop.csv" --speed 1.2 \
  --time 2016-06-06T11:00:00 --until 2016-06-06T11:20:00 --config "$out/walk_5m.json" --seed 2 \
  -o "$out/walk_5m.csv"
build/umbra -q shadowmatch "$dsm" "$out/walk_5m.csv" --dtm "$dtm" -o "$out/track.csv"
echo
echo "shadow matching the 20 min walk (errors in m against the truth):"
echo "| run | epochs | fix median / p80 | estimate median / p80 | fix cross median | estimate abs cross median | fix cross <= 3 m | estimate cross <= 3 m | estimate abs along median | right side: fix / estimate (epochs) |"
echo "|---|---|---|---|---|---|---|---|---|---|"
build/bench/shadow_eval "$dsm" "$out/walk_5m.csv" "$out/track.csv" --dtm "$dtm" --label "walk, 5 m"
# Road-side cuboids (seed 002): ten simulated drives 2 h 24 min apart along the straightest
# Gothenburg street with buildings on both sides, classes from the simulator's states.
cmake --build build -j 2 --target roadside_eval >/dev/null
read -r road w0 _ < <(build/bench/roadside_eval street "$dsm" "$dtm" \
  --box 147725,6398562,147949,6398775 --length 100 --min-width 12 -o "$out/drive.csv")
echo '{"position_sigma_open_m": 0, "position_sigma_canyon_m": 0}' >"$out/exact.json"
drives=()
for k in 0 1 2 3 4 5 6 7 8 9; do
  start=$(date -u -d "2016-06-06 00:00:00 UTC + $((k * 144)) min" +%Y-%m-%dT%H:%M:%S)
  until=$(date -u -d "2016-06-06 00:00:20 UTC + $((k * 144)) min" +%Y-%m-%dT%H:%M:%S)
  build/umbra -q simulate "$dsm" --nav "$nav" --walk "$out/drive.csv" --speed 10 --pause 0 \
    --rate 0.1 --time "$start" --until "$until" --config "$out/exact.json" --seed "$k" \
    -o "$out/drive_$k.csv"
  drives+=("$out/drive_$k.csv")
done
build/umbra -q roadside "${drives[@]}" --road "$road" --crs EPSG:3007 --road-width "$w0" \
  --depth 15 --antenna-height 1.5 --diffraction-allowance 5 -o "$out/cuboids.geojson" \
  --profile "$out/roadside_profile.csv" --plot "$out/roadside_profile.png" \
  --cityjson "$out/cuboids.city.json" --obj "$out/cuboids.obj"
echo
echo "road-side cuboids from 10 drives along $road (W0 $w0 m) against the DSM:"
echo "| run | cells | reached | building cells | median abs error (m) | p80 abs error (m) | median signed error (m) | buildings found | false buildings |"
echo "|---|---|---|---|---|---|---|---|---|"
build/bench/roadside_eval score "$dsm" "$dtm" "$out/roadside_profile.csv" --road "$road" \
  --road-width "$w0" --depth 15 --label "10 drives"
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
echo "  walk.csv, heights.csv         a simulated 12 h walk and every method's footprint heights"
echo "  heights/                      one footprint's composite image (Fig. 8) and curves (Fig. 5)"
echo "  walk_5m.csv, track.csv        a 20 min walk with a 5 m fix error and its shadow-matched track"
echo "  cuboids.geojson, cuboids.city.json, cuboids.obj   road-side cuboids (seed 002) from 10 drives"
echo "  roadside_profile.csv, roadside_profile.png        their per-cell heights, both sides (Fig. 5)"
