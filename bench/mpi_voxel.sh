#!/usr/bin/env bash
# Voxel maps over MPI ranks (docs/scale.md, part 3): the city-scale ray set of bench/voxel_city.sh
# (bench/voxel_city_rays: a synthetic SIDE x SIDE m city, street receivers, DSM-labelled rays)
# through one umbra process (1 and 2 threads) and through umbra-mpi at 1, 2 and 4 ranks of one
# thread each, every map written as .uvx and compared file by file with the one-process map.
# Appends rows to bench/results/mpi_voxel.md: wall time (reading, routing, accumulation, the
# gather of the tiles on rank 0 and its writing of the map), speed-up over 1 rank, ray copies
# sent, bytes the ranks sent each other, the largest rank's peak RSS.
# ONE_PROCESS=0 skips the one-process runs (the maps are then compared with the 1-rank map).
#   bash bench/mpi_voxel.sh [RAYS] [SIDE] [RES] [RULE] [build]
set -euo pipefail
cd "$(dirname "$0")/.."
rays=${1:-1000000}
side=${2:-2000}
res=${3:-1}
rule=${4:-octomap}
build=${5:-build}
command -v mpirun >/dev/null || { echo "mpirun not found: apt-get install openmpi-bin" >&2; exit 1; }
[ -x "$build/umbra-mpi" ] || { echo "$build/umbra-mpi not built (needs libopenmpi-dev)" >&2; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/umbra-mpi.XXXXXX")
trap 'rm -rf "$work"' EXIT
out=bench/results/mpi_voxel.md
bounds=$("$build/bench/voxel_city_rays" --rays "$rays" --side "$side" -o "$work/rays.csv" |
  sed -n 's/^bounds //p')
flags=(voxel --rays "$work/rays.csv" --bounds "$bounds" --resolution "$res" --origin auto
  --update "$rule" --json)
run() {  # label launcher...
  local label=$1
  shift
  /usr/bin/time -f "%e" -o "$work/$label.time" "$@" "${flags[@]}" -o "$work/$label.uvx" \
    >"$work/$label.json"
}
labels="ranks1 ranks2 ranks4"
reference=ranks1
if [ "${ONE_PROCESS:-1}" != 0 ]; then
  run one1 "$build/umbra" -q --threads 1
  run one2 "$build/umbra" -q --threads 2
  labels="one1 one2 $labels"
  reference=one1
fi
for n in 1 2 4; do
  run "ranks$n" mpirun --oversubscribe --allow-run-as-root -np "$n" "$build/umbra-mpi" -q --threads 1
done
field() { python3 -c "import json; print(json.load(open('$1')).get('$2', 0))"; }
[ -f "$out" ] || {
  echo "# Voxel maps over MPI ranks (bench/mpi_voxel.sh)"
  echo
  echo "| date | cores | rays | city | voxel | rule | run | wall s | vs 1 rank | ray copies | MB between ranks | peak RSS MiB (largest rank) | .uvx map |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} >"$out"
base=$(cat "$work/ranks1.time")
for label in $labels; do
  case $label in
    one1) what="umbra, 1 thread" ;;
    one2) what="umbra, 2 threads" ;;
    ranks*) what="umbra-mpi, ${label#ranks} ranks x 1 thread" ;;
  esac
  wall=$(cat "$work/$label.time")
  if diff -r "$work/$reference.uvx" "$work/$label.uvx" >/dev/null; then same=identical; else same=DIFFERENT; fi
  echo "| $(date -u +%Y-%m-%d) | $(nproc) | $rays | ${side} m x ${side} m | $res m | $rule | $what |" \
    "$wall | $(python3 -c "print(f'{$base / $wall:.2f}x')") | $(field "$work/$label.json" ray_copies) |" \
    "$(python3 -c "print(f'{$(field "$work/$label.json" communication_bytes) / 1e6:.1f}')") |" \
    "$(($(field "$work/$label.json" peak_rss_bytes) / 1048576)) | $same |" >>"$out"
done
rows=$(echo $labels | wc -w)
tail -n "$rows" "$out"
! grep -q DIFFERENT <(tail -n "$rows" "$out")
