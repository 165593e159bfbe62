#include "voxel/accumulate.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "kernels/voxel_common.h"
#include "voxel/batch_builder.hpp"
#include "voxel/noisy_or_batches.hpp"
#include "voxel/tile_groups.hpp"

namespace umbra::voxel {
namespace {

using Clock = SteadyClock;

}  // namespace

float octomap_ray_update(const VoxelRay& ray, const UpdateSettings& s) {
  const OctomapParameters& p = s.octomap;
  if (!s.soft) return (ray.log_ratio >= 0.0f ? p.miss : p.hit) * ray.weight;
  const float los = 1.0f / (1.0f + std::exp(-ray.log_ratio));
  return (los * p.miss + (1.0f - los) * p.hit) * ray.weight;
}

void UpdateSettings::validate() const {
  if (passes < 1 || passes > 100) fail("--passes {} must be 1..100", passes);
  if (!(prior_occupancy > 0.0 && prior_occupancy < 0.5))
    fail("--prior {:g} must be in (0, 0.5): the occupancy of a voxel no ray has crossed",
         prior_occupancy);
  if (!(noisy_or_clamp >= 1.0 && noisy_or_clamp <= 15.0))
    fail("the noisy-or clamp {:g} must be 1..15 log-odds", noisy_or_clamp);
  if (-std::log(prior_occupancy / (1 - prior_occupancy)) > noisy_or_clamp)
    fail("--prior {:g} lies below the clamping (log-odds -{:g})", prior_occupancy, noisy_or_clamp);
  if (batch_rays < 1) fail("the ray batch must hold at least one ray");
}

float UpdateSettings::initial_log_odds() const {
  return rule == UpdateRule::octomap
             ? 0.0f
             : static_cast<float>(std::log(prior_occupancy / (1.0 - prior_occupancy)));
}

void ColumnEvidence::reset(const VoxelMap& map) {
  first = map.min_key();
  const VoxelKey last = map.max_key();
  const double columns = (double(last.x) - first.x + 1) * (double(last.y) - first.y + 1);
  if (columns > 4e8)
    fail(
        "voxel: the height raster would have {:.3g} columns ({} x {} voxels of {:g} m); use "
        "coarser voxels or a smaller box",
        columns, last.x - first.x + 1, last.y - first.y + 1, map.volume.resolution);
  width = last.x - first.x + 1;
  height = last.y - first.y + 1;
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  rays.assign(n, 0);
  los.assign(n, 0);
  blocked.assign(n, 0);
}

void UpdateStats::add(const UpdateStats& o) {
  rays += o.rays;
  voxel_updates += o.voxel_updates;
  voxels_touched += o.voxels_touched;
  passes = std::max(passes, o.passes);
  traverse_seconds += o.traverse_seconds;
  kernel_seconds += o.kernel_seconds;
  apply_seconds += o.apply_seconds;
  tile_group_builds += o.tile_group_builds;
  most_tile_groups = std::max(most_tile_groups, o.most_tile_groups);
}

UpdateStats accumulate_rays(VoxelMap& map, std::span<const VoxelRay> rays,
                            const UpdateSettings& settings, kernels::VoxelRayKernel& kernel,
                            ColumnEvidence* evidence, Progress* progress, const RankShare* share) {
  settings.validate();
  map.rule = settings.rule;
  if (settings.rule == UpdateRule::octomap) {
    map.clamp_min = settings.octomap.clamp_min;
    map.clamp_max = settings.octomap.clamp_max;
  } else {
    map.clamp_min = static_cast<float>(-settings.noisy_or_clamp);
    map.clamp_max = static_cast<float>(settings.noisy_or_clamp);
  }
  UpdateStats stats;
  stats.rays = rays.size();
  const bool noisy = settings.rule == UpdateRule::noisy_or;
  const int passes = noisy ? settings.passes : 1;
  stats.passes = passes;
  // Each of P passes carries 1/P of every ray's evidence: the evidence counts once in all.
  const float pass_weight = 1.0f / static_cast<float>(passes);
  std::vector<float> update;  // the octomap rule's, per ray
  std::vector<std::uint64_t> batch_sums;

  BatchBuilder builder(map, settings.initial_log_odds());
  // Split over ranks, this rank's tiles only.
  std::function<bool(TileId)> rank_tiles;
  if (share != nullptr) rank_tiles = [tiles = share->tiles](TileId t) { return tiles->owns(t); };
  builder.keep_only(rank_tiles);
  NoisyOrBatches noisy_or(map, builder, kernel, pass_weight, stats);
  // The run's batches (all ranks' rays), each this rank's rays [held_first, held_end) of it.
  const std::uint64_t total = share != nullptr ? share->total_rays : rays.size();
  for (int pass = 0; pass < passes; ++pass) {
    ColumnEvidence* const pass_evidence = pass == 0 ? evidence : nullptr;
    builder.count_evidence(pass_evidence);
    std::size_t held_end = 0;
    for (std::uint64_t first = 0; first < total; first += settings.batch_rays) {
      const std::uint64_t last = std::min<std::uint64_t>(total, first + settings.batch_rays);
      const std::size_t held_first = held_end;
      if (share == nullptr)
        held_end = static_cast<std::size_t>(last);
      else
        while (held_end < rays.size() && share->index[held_end] < last) ++held_end;
      const auto batch_rays = rays.subspan(held_first, held_end - held_first);
      // Completes this rank's sums of its held rays (32-bit from a kernel, 64-bit gathered over
      // tile groups) with the other ranks' parts of the same rays: the one collective of a
      // batch, which every rank calls once whether or not it goes by tile groups.
      const auto over_ranks = [&](auto sums) {
        using Sum = typename decltype(sums)::value_type;
        batch_sums.assign(static_cast<std::size_t>(last - first), 0);
        for (std::size_t j = 0; j < sums.size(); ++j)
          batch_sums[static_cast<std::size_t>(share->index[held_first + j] - first)] = sums[j];
        share->group->sum(batch_sums);
        for (std::size_t j = 0; j < sums.size(); ++j)
          sums[j] = static_cast<Sum>(std::min<std::uint64_t>(
              batch_sums[static_cast<std::size_t>(share->index[held_first + j] - first)],
              kVoxelRaySumCap));
      };
      const kernels::RaySumExchange exchange = [&](std::span<std::uint32_t> sums) {
        over_ranks(sums);
        return true;
      };
      const auto advance = [&] {
        if (progress != nullptr) progress->advance(last - first);
      };
      if (batch_rays.empty()) {
        if (noisy && share != nullptr) exchange({});
        advance();
        continue;
      }
      if (noisy && map.store->budget_bytes() > 0) {
        const TileGroups groups(map, map.store->tile_bytes(map.bricks), batch_rays, pass == 0,
                                map.store->budget_bytes() / 2, rank_tiles);
        if (groups.size() > 1) {
          NoisyOrBatches::CompleteSums other_ranks;
          if (share != nullptr)
            other_ranks = [&](std::span<std::uint64_t> sums) { over_ranks(sums); };
          noisy_or.update_by_tile_groups(groups, batch_rays, pass_evidence, other_ranks,
                                         rank_tiles);
          advance();
          continue;
        }
      }
      map.store->between_batches(map.bricks);
      builder.stamp(map.store->next_batch());
      auto t = Clock::now();
      // The octomap rule on a host kernel works on the map's own slots: no batch numbering.
      const bool on_map = !noisy && kernel.indexes_whole_map();
      builder.build(batch_rays, !on_map);
      stats.traverse_seconds += seconds_since(t);
      if (noisy) {
        noisy_or.update_built(batch_rays, share != nullptr ? &exchange : nullptr);
        advance();
        continue;
      }
      update.resize(batch_rays.size());
      for (std::size_t r = 0; r < batch_rays.size(); ++r)
        update[r] = octomap_ray_update(batch_rays[r], settings);
      if (on_map) {
        stats.voxel_updates += builder.incidences();
        t = Clock::now();
        kernel.octomap(builder.map_batch(), update, map.clamp_min, map.clamp_max,
                       map.bricks.values());
        stats.kernel_seconds += seconds_since(t);
        advance();
        continue;
      }
      stats.voxel_updates += builder.batch().slots.size();
      // The map holds the batch's numbers in its voxels' values until they are written back.
      RestoreOnThrow restore(builder);
      t = Clock::now();
      kernel.octomap(builder.batch(), update, map.clamp_min, map.clamp_max, builder.beliefs());
      stats.kernel_seconds += seconds_since(t);
      t = Clock::now();
      builder.put_back_values();  // the kernel updated the beliefs in place
      restore.dismiss();
      stats.apply_seconds += seconds_since(t);
      advance();
    }
  }
  map.store->after_batches(map.bricks);
  stats.voxels_touched = builder.newly_touched();
  return stats;
}

}  // namespace umbra::voxel
