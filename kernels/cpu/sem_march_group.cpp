// Eight neighbouring targets of one row marched together. For a given azimuth every target's
// checkpoints are the same offsets, so the eight heights of one step are contiguous in memory
// and the loop vectorises. Each lane computes exactly the scalar march's tangents, so the
// result is bit-identical to march_naive / march_pyramid.
#include <algorithm>
#include <cmath>

#include "kernels/cpu/sem_march.hpp"
#include "kernels/sem_common.h"

namespace umbra::kernels::cpu {
namespace {

constexpr int kLanes = kGroupLanes;
constexpr int kFirstLevel = 3;  // as in the scalar march: chunks of 8, 16, 32, ... checkpoints
constexpr int kMaxBackoff = 8;
constexpr int kShortRest = 32;

// The vector helpers are inlined into each target clone, so no vector crosses an ABI boundary.
#pragma GCC diagnostic ignored "-Wpsabi"

// Eight lanes as one GCC/Clang vector (one AVX2 register, two SSE registers on the baseline).
typedef float Lanes __attribute__((vector_size(kLanes * sizeof(float))));

__attribute__((always_inline)) inline Lanes load_lanes(const float* p) {
  Lanes v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

__attribute__((always_inline)) inline void march_span(const float* base,
                                                      const std::int64_t* offset,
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

// Compiled for AVX2 and for the baseline; the loader picks the one the CPU runs.
__attribute__((target_clones("avx2", "default")))
void march_group(const RayTable& rays, int azimuth, const HeightGrid& grid,
                 const MaxPyramid* pyramid, CellIndex first, const float (&h0)[kGroupLanes],
                 const int (&end)[kGroupLanes], float (&best)[kGroupLanes]) {
  const int common_end = *std::min_element(end, end + kLanes);
  const std::int64_t* offset = rays.offset(azimuth);
  const float* inverse_distance = rays.inverse_distance(azimuth);
  const float* base = &grid.heights(first.row, first.col);

  if (pyramid == nullptr) {
    march_span(base, offset, inverse_distance, 1, common_end, h0, best);
  } else {
    const std::int32_t* d_row = rays.d_row(azimuth);
    const std::int32_t* d_col = rays.d_col(azimuth);
    const int top = pyramid->top_level();
    const int first_level = std::min(kFirstLevel, top);
    const float global_max = pyramid->global_max();
    // One bound for all lanes: the lowest observer and the lowest running maximum. The bound
    // falls as h0 rises, so it holds for every lane when it holds for these.
    const float h0_low = lowest(h0);
    float best_low = lowest(best);
    int level = first_level;
    int k = 1;
    // Where the bound keeps failing (near the target, among buildings) checking costs more
    // than marching: after each failure at the finest level, march twice as far before the
    // next check (up to kMaxBackoff chunks); a skip resets it.
    int backoff = 1;
    while (k < common_end) {
      if (umbra_tangent_bound(global_max, h0_low, inverse_distance[k],
                              inverse_distance[common_end - 1]) <= best_low)
        break;
      const int last = std::min(k + (1 << level), common_end) - 1;
      if (level > 0) {
        const float chunk_max = pyramid->box_max(
            level, first.row + std::min(d_row[k], d_row[last]),
            first.row + std::max(d_row[k], d_row[last]),
            first.col + std::min(d_col[k], d_col[last]),
            first.col + kLanes - 1 + std::max(d_col[k], d_col[last]));
        if (umbra_tangent_bound(chunk_max, h0_low, inverse_distance[k], inverse_distance[last]) <=
            best_low) {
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
      const int stop = std::min(k + (backoff << level), common_end);
      march_span(base, offset, inverse_distance, k, stop, h0, best);
      best_low = lowest(best);
      k = stop;
      backoff = std::min(2 * backoff, kMaxBackoff);
    }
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
