#!/usr/bin/env bash
# Builds the libFuzzer targets of every GNSS parser with clang (ASan + UBSan) and runs each for
# FUZZ_SECONDS seconds (default 20), seeded with the bundled data files. A crash, a sanitizer
# report or an exception other than umbra::Error fails the run; the input that caused it is
# left in build-fuzz/findings/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
if ! command -v clang++ >/dev/null; then
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends clang
fi
seconds=${FUZZ_SECONDS:-20}
cmake -S . -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DUMBRA_FUZZ=ON -DUMBRA_VULKAN=OFF -DUMBRA_BUILD_TESTS=OFF \
  -DUMBRA_BUILD_BENCH=OFF -DUMBRA_UNITY_BUILD=OFF >/dev/null
targets=(fuzz_rinex_nav fuzz_rinex_obs fuzz_sp3 fuzz_gnsslogger fuzz_observation_csv fuzz_smartloc)
cmake --build build-fuzz -j 2 --target "${targets[@]}"

seed() {  # seed TARGET FILE...
  mkdir -p "build-fuzz/corpus/$1"
  shift_target=$1
  shift
  cp "$@" "build-fuzz/corpus/$shift_target/"
}
rm -rf build-fuzz/corpus
mkdir -p build-fuzz/findings
d=data/gnss
seed fuzz_rinex_nav $d/smartloc_berlin/brdc1580.16n $d/smartloc_berlin/brdc1580.16g \
  $d/rtklib_testdata/07590920.05n $d/multignss_orbits/*.rnx $d/multignss_orbits/brdc1180.21n
seed fuzz_rinex_obs $d/rtklib_testdata/07590920.05o $d/gnss_lib_py/gnss_log_pixel7.23o \
  $d/smartloc_berlin/Berlin_Potsdamer_Platz.obs
seed fuzz_sp3 $d/multignss_orbits/*.SP3 $d/rtklib_testdata/igs15904.sp3
seed fuzz_gnsslogger $d/android/gsdc2021_pixel4/Pixel4_GnssLog.txt \
  $d/android/gsdc2023_pixel7pro/gnss_log.txt $d/android/ucl_london/*.txt
seed fuzz_observation_csv fuzz/seeds/observations.csv fuzz/seeds/observations.bin
seed fuzz_smartloc fuzz/seeds/smartloc_raw.csv  # the first 40 rows of the bundled export
for t in "${targets[@]}"; do
  echo "fuzz: $t for ${seconds} s"
  "build-fuzz/fuzz/$t" -max_total_time="$seconds" -max_len=65536 -timeout=10 \
    -artifact_prefix="build-fuzz/findings/$t-" -print_final_stats=1 "build-fuzz/corpus/$t" \
    2>&1 | grep -E "^(stat::number_of_executed_units|==|SUMMARY|Done)" || true
  if ls build-fuzz/findings/"$t"-* >/dev/null 2>&1; then
    echo "fuzz: $t found a failing input: $(ls build-fuzz/findings/"$t"-*)" >&2
    exit 1
  fi
done
echo "fuzz: no findings"
