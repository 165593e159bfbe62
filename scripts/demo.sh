#!/usr/bin/env bash
# The main job on the bundled real DSM (Gothenburg, 1 m lidar): installs the dependencies,
# builds Release, then runs bulk SEM at 360 azimuths with sky-view factor, renders the SVF and a
# skyplot, runs seed 000's sampling study, and prints where the outputs are.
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
