#!/usr/bin/env bash
# Issue 15 part 0: --method sweep in bounded memory. Bulk SEM of the Bilbao DSM (1359 x 1359,
# 360 azimuths, rays to the edge) with the default march (pyramid) and with the sweep under
# several --memory budgets (strips of rows); wall time, peak RSS, and whether every sweep cube
# equals the whole-DSM sweep's byte for byte.
#   bash bench/sweep_strips.sh [build] [budgets...]
set -euo pipefail
cd "$(dirname "$0")/.."
umbra=${1:-build}/umbra
shift || true
budgets=("$@")
[ ${#budgets[@]} -gt 0 ] || budgets=(2G 1G 600M 450M 400M)
[ -x /usr/bin/time ] || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq time
dsm=data/bilbao/BDSM.tif
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {  # name, then umbra arguments
  local name=$1
  shift
  if ! /usr/bin/time -f "%e %M" -o "$work/t" "$umbra" sem "$dsm" --all "$@" 2>"$work/log"; then
    printf '%-22s refused: %s\n' "$name" "$(grep -m1 'error' "$work/log" | cut -c1-150)"
    return 1
  fi
  read -r wall rss <"$work/t"
  strips=$(grep -o 'strips of [0-9]* rows' "$work/log" || echo "one strip (every cell)")
  printf '%-22s %7.1f s  peak RSS %6.0f MiB  %s\n' "$name" "$wall" "$(echo "$rss / 1024" | bc -l)" \
    "$strips"
}
echo "Bilbao 1359x1359, 360 azimuths, to the DSM edge, $(nproc) cores:"
run "pyramid (default)" -o "$work/pyramid.tif"
run "sweep, default budget" --method sweep -o "$work/sweep.tif"
for b in "${budgets[@]}"; do
  run "sweep, --memory $b" --method sweep --memory "$b" -o "$work/sweep_$b.tif" || continue
  cmp -s "$work/sweep.tif" "$work/sweep_$b.tif" && echo "  cube identical to the whole-DSM sweep" ||
    echo "  cube DIFFERENT from the whole-DSM sweep"
done
