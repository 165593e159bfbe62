#!/usr/bin/env bash
# The city-scale voxel run of docs/benchmarks.md through the shipped binary: N rays over a
# synthetic SIDE x SIDE m city (bench/voxel_city_rays: street receivers, DSM-labelled rays,
# street order), 150 m of height, at RES m voxels, under RULE; once as `umbra voxel` chooses
# (--order auto: tile by tile for the octomap rule), once under --memory BUDGET, and with
# WITH_RAYS=1 once more in batches against the whole map (--order rays, the only order of the
# noisy-or rule; it needs far more memory), all written as .uvx maps and compared file by file.
# Appends a row to bench/results/voxel_city.md; fails when the maps differ.
#   [WITH_RAYS=1] bash bench/voxel_city.sh [RAYS] [SIDE] [RES] [BUDGET] [RULE] [build]
set -euo pipefail
cd "$(dirname "$0")/.."
rays=${1:-1000000}
side=${2:-2000}
res=${3:-1}
budget=${4:-1G}
rule=${5:-octomap}
build=${6:-build}
with_rays=${WITH_RAYS:-0}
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
same=identical
compare() {  # label: against the first map, then removed (a city map at 0.5 m is 11 GB)
  diff -r "$work/auto.uvx" "$work/$1.uvx" >/dev/null || same=DIFFERENT
  rm -rf "$work/$1.uvx"
}
run auto
size=$(du -sh "$work/auto.uvx" | cut -f1)
run budget --memory "$budget" --swap-dir "$work"
compare budget
rays_cell="not run"
if [ "$with_rays" = 1 ]; then
  run rays --order rays
  compare rays
  read -r rs rk <"$work/rays.time"
  rays_cell="$rs s, $((rk / 1024)) MiB"
fi
field() { python3 -c "import json,sys; print(json.load(open('$1'))$2)"; }
header="| date | cores | rays | city | voxel | rule | order | voxel updates | known voxels | bytes/voxel | no budget: s, peak RSS | --memory: budget, s, peak RSS | --order rays: s, peak RSS | .uvx maps |"
[ -f "$out" ] || printf '# City-scale voxel runs (bench/voxel_city.sh)\n' >"$out"
grep -qF -- "$header" "$out" || printf '\n%s\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n' "$header" >>"$out"
read -r ms mk <"$work/auto.time"
read -r bs bk <"$work/budget.time"
echo "| $(date -u +%Y-%m-%d) | $(nproc) | $rays | ${side} m x ${side} m x 150 m | $res m | $rule |" \
  "$(field "$work/auto.json" "['order']") |" \
  "$(field "$work/auto.json" "['voxel_updates']") | $(field "$work/auto.json" "['known_voxels']") |" \
  "$(field "$work/auto.json" "['bytes_per_voxel']" | cut -c1-5) | $ms s, $((mk / 1024)) MiB |" \
  "$budget, $bs s, $((bk / 1024)) MiB | $rays_cell |" \
  "$same ($size) |" >>"$out"
tail -n 1 "$out"
[ "$same" = identical ]
