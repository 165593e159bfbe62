#include "voxel/octomap_ray.hpp"

#include <cmath>
#include <limits>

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
  const VoxelKey key_origin = key(origin), key_end = key(end);
  if (key_origin == key_end) return;
  keys.push_back(key_origin);
  // float maths where OctoMap's point3d is float, double where it is double.
  std::array<float, 3> direction{end[0] - origin[0], end[1] - origin[1], end[2] - origin[2]};
  const float length = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] +
                                 direction[2] * direction[2]);
  for (float& d : direction) d /= length;
  int step[3];
  double t_max[3], t_delta[3];
  AxisKey current[3] = {key_origin.x, key_origin.y, key_origin.z};
  const AxisKey target[3] = {key_end.x, key_end.y, key_end.z};
  for (int i = 0; i < 3; ++i) {
    step[i] = direction[i] > 0.0f ? 1 : direction[i] < 0.0f ? -1 : 0;
    if (step[i] != 0) {
      double border = centre(current[i]);
      border += static_cast<float>(step[i] * resolution_ * 0.5);
      t_max[i] = (border - static_cast<double>(origin[i])) / static_cast<double>(direction[i]);
      t_delta[i] = resolution_ / std::fabs(static_cast<double>(direction[i]));
    } else {
      t_max[i] = std::numeric_limits<double>::max();
      t_delta[i] = std::numeric_limits<double>::max();
    }
  }
  for (;;) {
    const int dim =
        t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    current[dim] += step[dim];
    t_max[dim] += t_delta[dim];
    if (current[0] == target[0] && current[1] == target[1] && current[2] == target[2]) return;
    // Past the ray's length without meeting the end voxel (rounding): stop, as OctoMap does.
    if (std::min(std::min(t_max[0], t_max[1]), t_max[2]) > static_cast<double>(length)) return;
    keys.push_back({current[0], current[1], current[2]});
  }
}

}  // namespace umbra::voxel
