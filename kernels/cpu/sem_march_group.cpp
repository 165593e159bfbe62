// Eight neighbouring targets of one row marched together. For a given azimuth every target's
// checkpoints are the same offsets, so the eight heights of one step are contiguous in memory
// and the loop vectorises. Each lane computes exactly the scalar march's tangents, so the
// result is bit-identical to march_naive / march_pyramid.
#include <algorithm>
#include <cmath>

#include "kernels/cpu/pyramid_walk.hpp"
#include "kernels/cpu/sem_march.hpp"
#include "kernels/sem_common.h"

namespace umbra::kernels::cpu {
namespace {

constexpr int kLanes = kGroupLanes;
constexpr int kShortRest = 32;  // checkpoints; a lane's rest shorter than this is marched outright

// The vector helpers are inlined into each target clone, so no vector crosses an ABI boundary.
#pragma GCC diagnostic ignored "-Wpsabi"

// Eight lanes as one GCC/Clang vector (one AVX2 register, two SSE registers on the baseline).
typedef float Lanes __attribute__((vector_size(kLanes * sizeof(float))));

__attribute__((always_inline)) inline Lanes load_lanes(const float* p) {
  Lanes v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

__attribute__((always_inline)) inline void march_span(const float* base, const std::int64_t* offset,
                                                      const float* inverse_distance, int begin,
                                                      int end, const float* h0, float* best) {
  const Lanes observer = load_lanes(h0);
  Lanes running = load_lanes(best);
  for (int k = begin; k < end; ++k) {
    // umbra_elevation_tangent on eight lanes: the same two IEEE operations per lane.
    const Lanes tangent = (load_lanes(base + offset[k]) - observer) * inverse_distance[k];
    running = tangent > running ? tangent : running;  // NaN (nodata) never wins
  }
  __builtin_memcpy(best, &running, sizeof running);
}

float lowest(const float* values) { return *std::min_element(values, values + kLanes); }

}  // namespace

// Compiled for AVX2 and for the baseline; the loader picks the one the CPU runs. `flatten`
// inlines the walk and its lambdas into each clone, so they run with the clone's instructions.
__attribute__((target_clones("avx2", "default"), flatten)) void march_group(
    const RayTable& rays, int azimuth, const HeightGrid& grid, const MaxPyramid* pyramid,
    CellIndex first, const float (&h0)[kGroupLanes], const int (&end)[kGroupLanes],
    float (&best)[kGroupLanes]) {
  const int common_end = *std::min_element(end, end + kLanes);
  const std::int64_t* offset = rays.offset(azimuth);
  const float* inverse_distance = rays.inverse_distance(azimuth);
  const float* base = &grid.heights(first.row, first.col);

  if (pyramid == nullptr || pyramid->top_level() == 0) {
    march_span(base, offset, inverse_distance, 1, common_end, h0, best);
  } else {
    float best_low = lowest(best);
    pyramid_walk(
        rays, azimuth, *pyramid, first, kLanes, lowest(h0), 1, common_end,
        [&](int k0, int k1) {
          march_span(base, offset, inverse_distance, k0, k1, h0, best);
          best_low = lowest(best);
        },
        [&] { return best_low; });
  }
  // Lanes whose rays run on past the shortest one finish alone; a short rest is marched
  // outright, bounding it would cost more.
  for (int j = 0; j < kLanes; ++j) {
    if (end[j] <= common_end) continue;
    const CellIndex target{first.row, first.col + j};
    best[j] = pyramid != nullptr && end[j] - common_end > kShortRest
                  ? march_pyramid(rays, azimuth, grid, *pyramid, target, h0[j], common_end, end[j],
                                  best[j])
                  : march_naive(rays, azimuth, grid, target, h0[j], common_end, end[j], best[j]);
  }
}

}  // namespace umbra::kernels::cpu
