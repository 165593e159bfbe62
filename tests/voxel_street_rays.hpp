#pragma once
// Street receivers for voxel tests: rays from 1.5 m above random points of a SIDE x SIDE m area
// towards random azimuths and elevations of 10..85 degrees, up to 40 m above the ground (so
// 40 m to 230 m long), 30 % of them blocked (log-ratio -2, else +2).
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "voxel/rays.hpp"

namespace umbra::test {

// The ray from 1.5 m above (x, y) towards azimuth `az` and elevation `el` (radians), `len` m long.
inline voxel::VoxelRay street_ray(double x, double y, double az, double el, double len,
                                  float log_ratio) {
  voxel::VoxelRay r;
  r.origin = {static_cast<float>(x), static_cast<float>(y), 1.5f};
  r.end = {static_cast<float>(x + len * std::sin(az) * std::cos(el)),
           static_cast<float>(y + len * std::cos(az) * std::cos(el)),
           static_cast<float>(1.5 + len * std::sin(el))};
  r.log_ratio = log_ratio;
  return r;
}

inline std::vector<voxel::VoxelRay> street_rays(int count, double side, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<voxel::VoxelRay> rays;
  for (int i = 0; i < count; ++i) {
    const double x = side * u(rng), y = side * u(rng);
    const double az = 2 * M_PI * u(rng), el = (10 + 75 * u(rng)) * M_PI / 180;
    const double len = 40 / std::sin(el);
    rays.push_back(street_ray(x, y, az, el, len, u(rng) < 0.3 ? -2.0f : 2.0f));
  }
  return rays;
}

}  // namespace umbra::test
