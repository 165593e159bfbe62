#include "voxel/octomap_ray.hpp"

#include <cmath>

namespace umbra::voxel {

AxisKey OctomapGrid::key(float coordinate) const {
  return static_cast<AxisKey>(std::floor(resolution_factor_ * static_cast<double>(coordinate))) +
         kOctomapKeyOffset;
}

double OctomapGrid::centre(AxisKey key) const {
  return (static_cast<double>(key - kOctomapKeyOffset) + 0.5) * resolution_;
}

bool OctomapGrid::octomap_range(const VoxelKey& k) {
  const auto in = [](AxisKey a) { return a >= 0 && a < 2 * kOctomapKeyOffset; };
  return in(k.x) && in(k.y) && in(k.z);
}

void OctomapGrid::ray_keys(const std::array<float, 3>& origin, const std::array<float, 3>& end,
                           std::vector<VoxelKey>& keys) const {
  keys.clear();
  OctomapRayWalk walk(*this, origin, end);
  if (walk.empty()) return;
  do keys.push_back(walk.key());
  while (walk.next());
}

}  // namespace umbra::voxel
