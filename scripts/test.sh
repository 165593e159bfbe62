#!/usr/bin/env bash
# Installs the dependencies, builds Release with warnings as errors, runs every test.
# UMBRA_SANITIZE=1 adds an ASan/UBSan build and runs the suite under it too.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
# octomap-tools: the voxel tests open umbra's .bt/.ot with OctoMap's own compare_octrees and
# convert_octree (tests skip, never pass, without them).
if ! command -v compare_octrees >/dev/null; then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends octomap-tools ||
    { "${sudo_cmd[@]}" apt-get update -qq &&
      DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends octomap-tools; }
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DUMBRA_WERROR=ON -DUMBRA_VULKAN=ON >/dev/null
cmake --build build -j 2
ctest --test-dir build -j 2 --output-on-failure
if [ "${UMBRA_SANITIZE:-0}" = 1 ]; then
  # The sanitizer build is also the build without Vulkan and MPI (the Release one covers the
  # Vulkan path and umbra-mpi), so that both stay optional without a third full build.
  # -O1 -g1 (line tables, enough for ASan's stack traces): about a third less compile time
  # than RelWithDebInfo's -O2 -g on 2 cores.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DUMBRA_WERROR=ON \
    -DUMBRA_SANITIZE=ON -DUMBRA_BUILD_BENCH=OFF -DUMBRA_VULKAN=OFF -DUMBRA_MPI=OFF >/dev/null
  cmake --build build-asan -j 2
  # GDAL and TBB keep process-lifetime allocations; leaks are not what this run looks for.
  ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-asan -j 2 --output-on-failure
fi
