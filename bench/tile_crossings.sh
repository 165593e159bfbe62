#!/usr/bin/env bash
# Issue 15 part 4 without MPI: tiles and ranks each ray of the city-scale voxel set reaches, per
# tile side, and the load of the busiest rank (bench/tile_crossings.cpp). Writes
# bench/results/tile_crossings.md.
#   bash bench/tile_crossings.sh [RAYS] [SIDE] [build]
set -euo pipefail
cd "$(dirname "$0")/.."
rays=${1:-1000000}
side=${2:-2000}
build=${3:-build}
work=$(mktemp -d "${TMPDIR:-/tmp}/umbra-cross.XXXXXX")
trap 'rm -rf "$work"' EXIT
bounds=$("$build/bench/voxel_city_rays" --rays "$rays" --side "$side" -o "$work/rays.csv" |
  sed -n 's/^bounds //p')
{
  echo "# Tiles and ranks per ray (bash bench/tile_crossings.sh $rays $side, $(date -u +%Y-%m-%d))"
  echo
  echo "City set of bench/voxel_city_rays: $rays rays, ${side} m x ${side} m, 150 m of height."
  echo
  "$build/bench/tile_crossings" --rays "$work/rays.csv" --bounds "$bounds" \
    --tiles 31.25,62.5,125,250,500,1000
} >bench/results/tile_crossings.md
cat bench/results/tile_crossings.md
