#!/usr/bin/env bash
# The tiling overhead of docs/scale.md: bulk SEM of the Bilbao DSM (1359 x 1359, 360 azimuths,
# --max-distance 300) in one process, against its 4-tile plan computed tile after tile in one
# process each (same threads) plus the VRT mosaic. Runs alternate, ROUNDS times; prints the
# medians and the overhead. The mosaic's COG is compared with the one-process cube's.
#   bash bench/tile_overhead.sh [build] [rounds]
set -euo pipefail
cd "$(dirname "$0")/.."
umbra=${1:-build}/umbra
rounds=${2:-3}
dsm=data/bilbao/BDSM.tif
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
settings=(--all --max-distance 300)
"$umbra" -q sem "$dsm" "${settings[@]}" --plan "$work/plan.json" --tiles 4
now() { date +%s.%N; }
one=() tiled=()
for r in $(seq "$rounds"); do
  t0=$(now)
  "$umbra" -q sem "$dsm" "${settings[@]}" -o "$work/one.tif"
  t1=$(now)
  rm -rf "$work/plan.tiles"
  for k in 0 1 2 3; do "$umbra" -q sem --plan "$work/plan.json" --tile "$k"; done
  "$umbra" -q mosaic "$work/plan.json" -o "$work/m.vrt"
  t2=$(now)
  one+=("$(echo "$t1 - $t0" | bc)") tiled+=("$(echo "$t2 - $t1" | bc)")
done
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END {print (NR % 2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
m1=$(median "${one[@]}") m2=$(median "${tiled[@]}")
# The values: the mosaic's COG against the one-process cube's COG, byte for byte.
"$umbra" -q mosaic "$work/plan.json" -o "$work/m.tif"
"$umbra" -q convert "$work/one.tif" "$work/one_cog.tif" --cog
cmp -s "$work/m.tif" "$work/one_cog.tif" && same="identical (COGs byte for byte)" || same=DIFFERENT
echo "Bilbao 1359x1359, 360 azimuths, --max-distance 300, $(nproc) cores, $rounds rounds:"
echo "one process ${one[*]} s (median $m1); 4 tiles + VRT ${tiled[*]} s (median $m2);"
# Rounds alternate, so each round's pair shares the machine's state of the moment: the median of
# the per-round overheads is the steadier figure on a noisy machine.
paired=()
for i in "${!one[@]}"; do paired+=("$(echo "100 * (${tiled[$i]} - ${one[$i]}) / ${one[$i]}" | bc -l)"); done
echo "overhead $(echo "scale=1; 100 * ($m2 - $m1) / $m1" | bc) % (medians), $(printf '%.1f' "$(median "${paired[@]}")") % (median of the rounds' own); mosaic values $same"
