#include "voxel/voxel_map.hpp"

namespace umbra::voxel {

const char* to_string(UpdateRule rule) {
  return rule == UpdateRule::octomap ? "octomap" : "noisy-or";
}

VoxelKey VoxelMap::min_key() const {
  const Box3 b = volume.local_bounds();
  return grid().key(
      {static_cast<float>(b.min[0]), static_cast<float>(b.min[1]), static_cast<float>(b.min[2])});
}

VoxelKey VoxelMap::max_key() const {
  const Box3 b = volume.local_bounds();
  // The box's upper faces belong to the voxels below them.
  const OctomapGrid g = grid();
  VoxelKey k = g.key(
      {static_cast<float>(b.max[0]), static_cast<float>(b.max[1]), static_cast<float>(b.max[2])});
  const double res = volume.resolution;
  if (g.centre(k.x) - 0.5 * res >= b.max[0]) --k.x;
  if (g.centre(k.y) - 0.5 * res >= b.max[1]) --k.y;
  if (g.centre(k.z) - 0.5 * res >= b.max[2]) --k.z;
  return k;
}

}  // namespace umbra::voxel
