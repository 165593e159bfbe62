#!/usr/bin/env bash
# Times `umbra visibility` on 1e5 observations at 1e4 distinct receiver positions of the bundled
# Gothenburg DSM (target: < 10 s on the 2-core CI machine, CPU backend).
#   bash bench/visibility_bench.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
dsm=data/gothenburg/DSM_KRbig.tif
"$build/bench/make_visibility_input" "$dsm" 10000 10 "$work/obs.csv"
echo "input: $(($(wc -l <"$work/obs.csv") - 1)) observations, 10000 positions, $dsm, 1 deg azimuths"
/usr/bin/time -f "umbra visibility: %e s wall, %M KiB peak" \
  "$build/umbra" -q visibility "$dsm" "$work/obs.csv" -o "$work/rows.csv" --table "$work/sats.csv"
