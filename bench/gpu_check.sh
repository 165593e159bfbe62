#!/usr/bin/env bash
# The GPU check of docs/benchmarks.md, for a machine with a real GPU and a built umbra: the
# devices, the CPU-Vulkan parity tests on that GPU, and `umbra bench` on the bundled DSM and on
# an 8000 x 8000 synthetic city at 360 azimuths (against the 2-thread CPU backend on the same
# row sample, then the GPU alone on every cell).
#   bash bench/gpu_check.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
out=${2:-out/gpu_check}
umbra="$build/umbra"
mkdir -p "$out"
"$umbra" devices | tee "$out/devices.txt"
ctest --test-dir "$build" -L parity --output-on-failure 2>&1 | tee "$out/parity.txt"
"$umbra" -q --threads 2 bench data/gothenburg/DSM_KRbig.tif --repeat 5 --json \
  >"$out/bench_gothenburg.json"
"$umbra" -q --threads 2 bench --size 8000 --azimuth-step 1 --targets "${TARGETS:-256000}" \
  --repeat 3 --json >"$out/bench_8000_sample.json"
"$umbra" -q bench --size 8000 --azimuth-step 1 --backends vulkan --repeat 2 --json \
  >"$out/bench_8000_full.json"
# The voxel ray family on 200 000 synthetic rays, both backends.
"$umbra" -q --threads 2 bench --kernel voxel_rays --targets 200000 --repeat 3 --json \
  >"$out/bench_voxel_rays.json"
grep -h -E '"(backend|device|median|cell_azimuths_per_second|voxel_updates_per_second|speedup_vs_cpu|same_as_cpu)"' \
  "$out"/bench_*.json
