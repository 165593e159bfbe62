#include "voxel/noisy_or_batches.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <cmath>

#include "core/elapsed.hpp"
#include "kernels/voxel_common.h"

namespace umbra::voxel {
namespace {

// Returns the allocator's free pages to the system: between the tile groups of a batch, what
// one group's lists freed would otherwise stay resident beside the next group's bricks.
void give_back_free_memory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

}  // namespace

NoisyOrBatches::NoisyOrBatches(VoxelMap& map, BatchBuilder& builder,
                               kernels::VoxelRayKernel& kernel, float pass_weight,
                               UpdateStats& stats)
    : map_(map), builder_(builder), kernel_(kernel), pass_weight_(pass_weight), stats_(stats) {}

kernels::NoisyOrRays NoisyOrBatches::inputs(std::span<const VoxelRay> rays) {
  ratio_minus_one_.resize(rays.size());
  weight_.resize(rays.size());
  for (std::size_t r = 0; r < rays.size(); ++r) {
    ratio_minus_one_[r] =
        static_cast<float>(std::exp(static_cast<double>(rays[r].log_ratio)) - 1.0);
    weight_[r] = rays[r].weight * pass_weight_;
  }
  return kernels::NoisyOrRays{ratio_minus_one_, weight_};
}

void NoisyOrBatches::zero_deltas() {
  delta_.resize(builder_.globals().size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, delta_.size(), 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      std::fill(delta_.begin() + static_cast<std::ptrdiff_t>(range.begin()),
                                delta_.begin() + static_cast<std::ptrdiff_t>(range.end()),
                                std::int64_t{0});
                    });
}

void NoisyOrBatches::apply_deltas() {
  const auto globals = builder_.globals();
  const std::vector<float>& belief = builder_.beliefs();
  const std::span<float> values = map_.bricks.values();
  const double lo = map_.clamp_min, hi = map_.clamp_max;
  tbb::parallel_for(std::size_t{0}, globals.size(), [&](std::size_t u) {
    const double v = static_cast<double>(belief[u]) +
                     static_cast<double>(delta_[u]) / static_cast<double>(kVoxelFixedOne);
    values[globals[u]] = static_cast<float>(std::clamp(v, lo, hi));
  });
}

void NoisyOrBatches::update_built(std::span<const VoxelRay> rays,
                                  const kernels::RaySumExchange* exchange) {
  stats_.voxel_updates += builder_.batch().slots.size();
  // The map holds the batch's numbers in its voxels' values until they are written back.
  RestoreOnThrow restore(builder_);
  auto t = SteadyClock::now();
  zero_deltas();
  kernel_.noisy_or(builder_.batch(), inputs(rays), builder_.beliefs(), delta_, exchange);
  stats_.kernel_seconds += seconds_since(t);
  t = SteadyClock::now();
  apply_deltas();
  restore.dismiss();
  stats_.apply_seconds += seconds_since(t);
}

void NoisyOrBatches::update_by_tile_groups(const TileGroups& groups, std::span<const VoxelRay> rays,
                                           ColumnEvidence* evidence,
                                           const CompleteSums& complete_sums,
                                           const std::function<bool(TileId)>& rank_tiles) {
  const std::size_t budget = map_.store->budget_bytes();
  whole_sums_.assign(rays.size(), 0);
  group_picks_.resize(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) groups.rays_of(g, rays, group_picks_[g]);
  for (int half = 0; half < 2; ++half) {
    if (half == 1 && complete_sums) complete_sums(whole_sums_);
    for (std::size_t k = 0; k < groups.size(); ++k) {
      // The second half walks the groups back: the last group's tiles are still in memory.
      const std::size_t g = half == 0 ? k : groups.size() - 1 - k;
      if (group_picks_[g].empty()) continue;
      const auto in_group = [&groups, g, &rank_tiles](TileId t) {
        return groups.contains(g, t) && (!rank_tiles || rank_tiles(t));
      };
      update_group(in_group, budget - std::min(budget, groups.estimated_bytes(g)), group_picks_[g],
                   rays, half == 0, half == 0 ? evidence : nullptr);
    }
  }
  builder_.keep_only(rank_tiles);
  stats_.most_tile_groups = std::max(stats_.most_tile_groups, groups.size());
}

void NoisyOrBatches::update_group(const std::function<bool(TileId)>& in_group, std::size_t room,
                                  const std::vector<std::uint32_t>& picked,
                                  std::span<const VoxelRay> rays, bool sums_half,
                                  ColumnEvidence* evidence) {
  group_rays_.resize(picked.size());
  for (std::size_t j = 0; j < picked.size(); ++j) group_rays_[j] = rays[picked[j]];
  map_.store->make_room(map_.bricks, room, in_group);
  builder_.stamp(map_.store->next_batch());
  builder_.keep_only(in_group);
  builder_.count_evidence(evidence);
  auto t = SteadyClock::now();
  builder_.build(group_rays_);
  stats_.traverse_seconds += seconds_since(t);
  map_.store->after_group(map_.bricks);
  ++stats_.tile_group_builds;
  RestoreOnThrow restore(builder_);
  t = SteadyClock::now();
  if (!sums_half) zero_deltas();
  // The sums half adds this group's part of each ray's sum; the deltas half gives the kernel
  // the whole ray's sum back.
  const kernels::RaySumExchange exchange = [&](std::span<std::uint32_t> sums) {
    for (std::size_t j = 0; j < sums.size(); ++j) {
      std::uint64_t& whole = whole_sums_[picked[j]];
      if (sums_half)
        whole += sums[j];
      else
        sums[j] = static_cast<std::uint32_t>(std::min<std::uint64_t>(whole, kVoxelRaySumCap));
    }
    return !sums_half;
  };
  kernel_.noisy_or(builder_.batch(), inputs(group_rays_), builder_.beliefs(),
                   sums_half ? std::span<std::int64_t>() : std::span<std::int64_t>(delta_),
                   &exchange);
  stats_.kernel_seconds += seconds_since(t);
  t = SteadyClock::now();
  if (sums_half) {
    builder_.put_back_values();  // nothing changed: the first half gathers sums
  } else {
    stats_.voxel_updates += builder_.batch().slots.size();
    apply_deltas();
  }
  restore.dismiss();
  builder_.release_lists();
  give_back_free_memory();
  stats_.apply_seconds += seconds_since(t);
}

}  // namespace umbra::voxel
