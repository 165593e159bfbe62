#pragma once
// The pyramid traversal shared by the scalar march and the eight-lane march.
#include <algorithm>

#include "kernels/max_pyramid.hpp"
#include "kernels/pyramid_walk_common.h"
#include "kernels/sem_common.h"
#include "kernels/sem_rays.hpp"

namespace umbra::kernels::cpu {

// Walks checkpoints [begin, end) of `azimuth` for `width` targets side by side in one row,
// starting at `first`, observers no lower than h0_low. A chunk is skipped when the bound of its
// pyramid blocks cannot beat lowest_best(), the smallest running maximum of the targets (the
// bound falls as h0 rises, so one bound holds for all). march(k0, k1) marches [k0, k1).
// Checkpoint distances grow along the ray, so inverse_distance[k] and [last] bound a chunk's.
template <class March, class LowestBest>
void pyramid_walk(const RayTable& rays, int azimuth, const MaxPyramid& pyramid, CellIndex first,
                  int width, float h0_low, int begin, int end, March&& march,
                  LowestBest&& lowest_best) {
  const float* inverse_distance = rays.inverse_distance(azimuth);
  const std::int32_t* d_row = rays.d_row(azimuth);
  const std::int32_t* d_col = rays.d_col(azimuth);
  const int top = pyramid.top_level();
  const int first_level = std::min(kFirstLevel, top);
  const float global_max = pyramid.global_max();
  int level = first_level;
  int backoff = 1;
  int k = begin;
  while (k < end) {
    // Nothing ahead can beat the running maxima: the rays stop.
    if (umbra_tangent_bound(global_max, h0_low, inverse_distance[k], inverse_distance[end - 1]) <=
        lowest_best())
      return;
    const int last = std::min(k + (1 << level), end) - 1;
    if (level > 0) {
      const float chunk_max = pyramid.box_max(
          level, first.row + std::min(d_row[k], d_row[last]),
          first.row + std::max(d_row[k], d_row[last]), first.col + std::min(d_col[k], d_col[last]),
          first.col + width - 1 + std::max(d_col[k], d_col[last]));
      if (umbra_tangent_bound(chunk_max, h0_low, inverse_distance[k], inverse_distance[last]) <=
          lowest_best()) {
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
    march(k, stop);
    k = stop;
    backoff = std::min(2 * backoff, kMaxBackoff);
  }
}

}  // namespace umbra::kernels::cpu
