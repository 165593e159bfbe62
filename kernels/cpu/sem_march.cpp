#include "kernels/cpu/sem_march.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "kernels/cpu/pyramid_walk.hpp"
#include "kernels/sem_common.h"

namespace umbra::kernels::cpu {

float march_naive(const RayTable& rays, int azimuth, const HeightGrid& grid, CellIndex target,
                  float h0, int begin, int end, float best) {
  const std::int64_t* offset = rays.offset(azimuth);
  const float* inverse_distance = rays.inverse_distance(azimuth);
  const float* base = &grid.heights(target.row, target.col);
  for (int k = begin; k < end; ++k) {
    const float tangent = umbra_elevation_tangent(base[offset[k]], h0, inverse_distance[k]);
    if (tangent > best) best = tangent;  // NaN (nodata) never compares greater
  }
  return best;
}

float march_pyramid(const RayTable& rays, int azimuth, const HeightGrid& grid,
                    const MaxPyramid& pyramid, CellIndex target, float h0, int begin, int end,
                    float best) {
  if (pyramid.top_level() == 0)
    return march_naive(rays, azimuth, grid, target, h0, begin, end, best);
  pyramid_walk(
      rays, azimuth, pyramid, target, 1, h0, begin, end,
      [&](int k0, int k1) { best = march_naive(rays, azimuth, grid, target, h0, k0, k1, best); },
      [&] { return best; });
  return best;
}

int argmax_checkpoint(const RayTable& rays, int azimuth, const HeightGrid& grid, CellIndex target,
                      float h0, int end) {
  const std::int64_t* offset = rays.offset(azimuth);
  const float* inverse_distance = rays.inverse_distance(azimuth);
  const float* base = &grid.heights(target.row, target.col);
  float best = -std::numeric_limits<float>::infinity();
  int best_k = 0;
  for (int k = 1; k < end; ++k) {
    const float tangent = umbra_elevation_tangent(base[offset[k]], h0, inverse_distance[k]);
    if (tangent > best) {
      best = tangent;
      best_k = k;
    }
  }
  return best_k;
}

std::uint32_t count_nodata(const RayTable& rays, int azimuth, const HeightGrid& grid,
                           CellIndex target, int end) {
  const std::int64_t* offset = rays.offset(azimuth);
  const float* base = &grid.heights(target.row, target.col);
  std::uint32_t count = 0;
  for (int k = 1; k < end; ++k) count += std::isnan(base[offset[k]]) ? 1u : 0u;
  return count;
}

}  // namespace umbra::kernels::cpu
