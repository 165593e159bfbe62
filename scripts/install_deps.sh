#!/usr/bin/env bash
# Installs umbra's build and test dependencies: Debian 12 packages only. Run as root (or with
# sudo). Skips apt entirely when everything is already installed.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libgdal-dev gdal-bin zlib1g-dev libtbb-dev libeigen3-dev libopencv-dev liboctomap-dev
  libvulkan-dev glslc mesa-vulkan-drivers
  libcli11-dev libfmt-dev nlohmann-json3-dev libgtest-dev libbenchmark-dev
  parallel  # GNU parallel: the tile-plan test runs its tiles as 4 processes through it
  openmpi-bin libopenmpi-dev  # umbra-mpi (voxel maps over MPI ranks) and its mpirun test
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "umbra: all build dependencies are installed"
  exit 0
fi
echo "umbra: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
