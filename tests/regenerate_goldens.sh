#!/usr/bin/env bash
# Regenerates tests/data/golden_sem_gothenburg.json: GDAL checksums of bands of the bulk SEM
# cube of the bundled Gothenburg DSM. Run after an intended change of the SEM algorithm and
# say in the commit why the numbers moved. Needs a built umbra (default build/umbra) and gdalinfo.
set -euo pipefail
cd "$(dirname "$0")/.."
umbra=${UMBRA:-build/umbra}
step=15
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$umbra" -q sem data/gothenburg/DSM_KRbig.tif --all --azimuth-step "$step" -o "$tmp/cube.tif"
checksums=$(gdalinfo -checksum "$tmp/cube.tif" | awk '/^Band /{band=$2} /Checksum=/{split($0,a,"="); print band, a[2]}')
{
  echo "{"
  echo "  \"command\": \"umbra sem data/gothenburg/DSM_KRbig.tif --all --azimuth-step $step -o cube.tif\","
  echo "  \"regenerate\": \"tests/regenerate_goldens.sh\","
  echo "  \"azimuth_step_deg\": $step,"
  echo "  \"band_checksums\": {"
  echo "$checksums" | awk 'NR%6==1 {printf "%s    \"%s\": %s", sep, $1, $2; sep=",\n"} END {print ""}'
  echo "  }"
  echo "}"
} > tests/data/golden_sem_gothenburg.json
cat tests/data/golden_sem_gothenburg.json
