#include "voxel/noisy_or_batches.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/elapsed.hpp"
#include "kernels/voxel_common.h"
#include "voxel/octomap_ray.hpp"
#include "voxel/ranks.hpp"

namespace umbra::voxel {
namespace {

// Returns the allocator's free pages to the system, once a batch's tile groups are done: the
// groups' lists stay resident beside the next batch's bricks otherwise. Not between the groups
// of a batch: each group's lists take the pages the one before freed, and a page given back
// faults in again there (3-4.5 times the page faults and 3-11 % of the time of the city runs,
// for the same peak RSS: docs/benchmarks.md).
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

void NoisyOrBatches::cut_into_pieces(std::span<const VoxelRay> rays) {
  const OctomapGrid grid = map_.grid();
  constexpr std::size_t kChunk = 256;
  const std::size_t chunks = (rays.size() + kChunk - 1) / kChunk;
  std::vector<std::vector<RayPiece>> parts(chunks);
  piece_first_.assign(rays.size() + 1, 0);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::vector<RayPiece>& out = parts[c];
    const std::size_t last = std::min(rays.size(), (c + 1) * kChunk);
    for (std::size_t r = c * kChunk; r < last; ++r) {
      OctomapRayWalk walk(grid, rays[r].origin, rays[r].end);
      if (walk.empty()) continue;  // OctoMap's ray crosses no voxel
      const std::size_t first = out.size();
      out.push_back({TileSharding::tile_of_key(walk.key()), {}, 1});
      while (walk.next()) {
        if (walk.last_axis() != 2) {  // a step in z stays in its tile
          const TileId t = TileSharding::tile_of_key(walk.key());
          if (!(t == out.back().tile)) out.push_back({t, walk.steps(), 0});
        }
        ++out.back().voxels;
      }
      piece_first_[r + 1] = static_cast<std::uint32_t>(out.size() - first);
    }
  });
  for (std::size_t r = 0; r < rays.size(); ++r) piece_first_[r + 1] += piece_first_[r];
  pieces_.clear();
  pieces_.reserve(piece_first_.back());
  for (const std::vector<RayPiece>& part : parts)
    pieces_.insert(pieces_.end(), part.begin(), part.end());
}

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
  const auto cut = SteadyClock::now();
  cut_into_pieces(rays);
  stats_.traverse_seconds += seconds_since(cut);
  whole_sums_.assign(rays.size(), 0);
  // Each group's rays: those with a piece in its tiles (and this rank's), in batch order.
  group_picks_.resize(groups.size());
  for (std::vector<std::uint32_t>& picked : group_picks_) picked.clear();
  for (std::uint32_t r = 0; r < rays.size(); ++r)
    for (std::uint32_t k = piece_first_[r]; k < piece_first_[r + 1]; ++k) {
      const TileId tile = pieces_[k].tile;
      const std::size_t g = groups.group_of(tile);
      if (g == groups.size() || (rank_tiles && !rank_tiles(tile))) continue;
      if (group_picks_[g].empty() || group_picks_[g].back() != r) group_picks_[g].push_back(r);
    }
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
  builder_.count_evidence(evidence);
  give_back_free_memory();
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
  builder_.count_evidence(evidence);
  // The group's pieces of each ray, walked on from one piece to the next one in the group.
  const OctomapGrid grid = map_.grid();
  const BatchBuilder::RayKeys keys_of = [&](std::size_t j, std::vector<VoxelKey>& keys) {
    keys.clear();
    const VoxelRay& ray = group_rays_[j];
    const std::uint32_t r = picked[j];
    std::optional<OctomapRayWalk> walk;
    bool walking = false;  // the walk stands on the last voxel of the piece before
    for (std::uint32_t k = piece_first_[r]; k < piece_first_[r + 1]; ++k) {
      const RayPiece& piece = pieces_[k];
      if (!in_group(piece.tile)) {
        walking = false;
        continue;
      }
      if (walking) {
        walk->next();
      } else {
        walk.emplace(grid, ray.origin, ray.end);
        walk->skip(piece.steps);
      }
      keys.push_back(walk->key());
      for (std::uint32_t i = 1; i < piece.voxels; ++i) {
        walk->next();
        keys.push_back(walk->key());
      }
      walking = true;
    }
  };
  auto t = SteadyClock::now();
  builder_.build(group_rays_, /*numbered=*/true, &keys_of);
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
  stats_.apply_seconds += seconds_since(t);
}

}  // namespace umbra::voxel
