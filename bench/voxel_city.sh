#!/usr/bin/env bash
# The city-scale voxel run of docs/benchmarks.md through the shipped binary: N rays over a
# synthetic SIDE x SIDE m city (bench/voxel_city_rays: street receivers, DSM-labelled rays,
# street order), 150 m of height, at RES m voxels, with the octomap rule; once with the map in
# memory and once under --memory BUDGET (tiles paged to disk), both written as .uvx maps and
# compared file by file. Appends a row to bench/results/voxel_city.md.
#   bash bench/voxel_city.sh [RAYS] [SIDE] [RES] [BUDGET] [RULE] [build]
set -euo pipefail
cd "$(dirname "$0")/.."
rays=${1:-1000000}
side=${2:-2000}
res=${3:-1}
budget=${4:-1G}
rule=${5:-octomap}
build=${6:-build}
work=$(mktemp -d "${TMPDIR:-/tmp}/umbra-city.XXXXXX")
trap 'rm -rf "$work"' EXIT
out=bench/results/voxel_city.md

bounds=$("$build/bench/voxel_city_rays" --rays "$rays" --side "$side" -o "$work/rays.csv" |
  sed -n 's/^bounds //p')
run() {  # label extra-flags...
  local label=$1
  shift
  /usr/bin/time -f "%e %M" -o "$work/$label.time" "$build/umbra" -q voxel --rays "$work/rays.csv" \
    --bounds "$bounds" --resolution "$res" --origin auto --update "$rule" "$@" \
    -o "$work/$label.uvx" --json >"$work/$label.json"
}
run memory
run budget --memory "$budget" --swap-dir "$work"
if diff -r "$work/memory.uvx" "$work/budget.uvx" >/dev/null; then same=identical; else same=DIFFERENT; fi
field() { python3 -c "import json,sys; print(json.load(open('$1'))$2)"; }
[ -f "$out" ] || {
  echo "# City-scale voxel runs (bench/voxel_city.sh)"
  echo
  echo "| date | cores | rays | city | voxel | rule | voxel updates | known voxels | bytes/voxel | in memory: s, peak RSS | --memory: budget, s, peak RSS, tiles out/in | .uvx maps |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
} >"$out"
read -r ms mk <"$work/memory.time"
read -r bs bk <"$work/budget.time"
echo "| $(date -u +%Y-%m-%d) | $(nproc) | $rays | ${side} m x ${side} m x 150 m | $res m | $rule |" \
  "$(field "$work/memory.json" "['voxel_updates']") | $(field "$work/memory.json" "['known_voxels']") |" \
  "$(field "$work/memory.json" "['bytes_per_voxel']" | cut -c1-5) | $ms s, $((mk / 1024)) MiB |" \
  "$budget, $bs s, $((bk / 1024)) MiB, $(field "$work/budget.json" "['tiles_paged_out']")/$(field "$work/budget.json" "['tiles_read']") |" \
  "$same ($(du -sh "$work/memory.uvx" | cut -f1)) |" >>"$out"
tail -n 1 "$out"
[ "$same" = identical ]
