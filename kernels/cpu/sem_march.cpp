#include "kernels/cpu/sem_march.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "kernels/sem_common.h"

namespace umbra::kernels::cpu {
namespace {

// Rays are bounded in chunks of 2^L consecutive checkpoints, L from kFirstLevel up: a chunk
// spans at most 2^L cells on each axis, so at most 2 x 2 pyramid blocks of level L cover it.
constexpr int kFirstLevel = 3;
constexpr int kMaxBackoff = 8;

}  // namespace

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
  const std::int64_t* offset = rays.offset(azimuth);
  const float* inverse_distance = rays.inverse_distance(azimuth);
  const std::int32_t* d_row = rays.d_row(azimuth);
  const std::int32_t* d_col = rays.d_col(azimuth);
  const float* base = &grid.heights(target.row, target.col);
  const int top = pyramid.top_level();
  const int first_level = std::min(kFirstLevel, top);
  const float global_max = pyramid.global_max();
  int level = first_level;
  int k = begin;
  int backoff = 1;  // as in march_group: march further after each failed bound
  while (k < end) {
    // Nothing ahead can beat the running maximum: the ray stops.
    if (umbra_tangent_bound(global_max, h0, inverse_distance[k], inverse_distance[end - 1]) <=
        best)
      break;
    const int last = std::min(k + (1 << level), end) - 1;
    if (level > 0) {
      // Checkpoint distances grow along the ray, so inverse_distance[k] and [last] bound the chunk.
      const float chunk_max = pyramid.box_max(
          level, target.row + std::min(d_row[k], d_row[last]),
          target.row + std::max(d_row[k], d_row[last]), target.col + std::min(d_col[k], d_col[last]),
          target.col + std::max(d_col[k], d_col[last]));
      if (umbra_tangent_bound(chunk_max, h0, inverse_distance[k], inverse_distance[last]) <= best) {
        k = last + 1;
        level = std::min(level + 1, top);
        backoff = 1;
        continue;
      }
      if (level > first_level) {
        --level;
        continue;
      }
    }
    const int stop = std::min(k + (backoff << level), end);
    for (; k < stop; ++k) {
      const float tangent = umbra_elevation_tangent(base[offset[k]], h0, inverse_distance[k]);
      if (tangent > best) best = tangent;
    }
    backoff = std::min(2 * backoff, kMaxBackoff);
  }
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
