#include "voxel/accumulate.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "kernels/voxel_common.h"

namespace umbra::voxel {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr std::size_t kTraversalChunk = 256;  // rays per parallel traversal task

// A batch of rays traversed and numbered: keys per chunk, then slots of the batch.
class BatchBuilder {
 public:
  BatchBuilder(VoxelMap& map, float initial, ColumnEvidence* evidence)
      : map_(map), grid_(map.grid()), initial_(initial), evidence_(evidence) {}

  void build(std::span<const VoxelRay> rays) {
    const std::size_t chunks = (rays.size() + kTraversalChunk - 1) / kTraversalChunk;
    if (chunk_keys_.size() < chunks) {
      chunk_keys_.resize(chunks);
      chunk_lengths_.resize(chunks);
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        std::vector<VoxelKey> keys;
                        for (std::size_t c = range.begin(); c != range.end(); ++c) {
                          auto& out = chunk_keys_[c];
                          auto& lengths = chunk_lengths_[c];
                          out.clear();
                          lengths.clear();
                          const std::size_t last = std::min(rays.size(), (c + 1) * kTraversalChunk);
                          for (std::size_t r = c * kTraversalChunk; r < last; ++r) {
                            grid_.ray_keys(rays[r].origin, rays[r].end, keys);
                            out.insert(out.end(), keys.begin(), keys.end());
                            lengths.push_back(static_cast<std::uint32_t>(keys.size()));
                          }
                        }
                      });
    // Numbering in ray order (serial: the map's hash grows here).
    ray_first_.assign(1, 0);
    slots_.clear();
    globals_.clear();
    std::size_t r = 0;
    for (std::size_t c = 0; c < chunks; ++c) {
      const auto& keys = chunk_keys_[c];
      std::size_t k = 0;
      for (const std::uint32_t length : chunk_lengths_[c]) {
        for (std::uint32_t i = 0; i < length; ++i, ++k) {
          const std::uint32_t global = map_.bricks.touch_slot(keys[k], initial_);
          if (global >= local_of_.size()) local_of_.resize(map_.bricks.slots(), 0);
          std::uint32_t& local = local_of_[global];
          if (local == 0) {
            globals_.push_back(global);
            local = static_cast<std::uint32_t>(globals_.size());
          }
          slots_.push_back(local - 1);
        }
        if (evidence_ != nullptr)
          count_columns(std::span(keys).subspan(k - length, length), rays[r].log_ratio >= 0.0f);
        ray_first_.push_back(static_cast<std::uint32_t>(slots_.size()));
        ++r;
      }
    }
    for (const std::uint32_t g : globals_) local_of_[g] = 0;
  }

  kernels::VoxelRayBatch batch() const { return {ray_first_, slots_}; }
  // Global slot of each batch slot.
  std::span<const std::uint32_t> globals() const { return globals_; }

 private:
  void count_columns(std::span<const VoxelKey> keys, bool los) {
    ColumnEvidence& e = *evidence_;
    bool first = true;
    VoxelKey previous;
    for (const VoxelKey& k : keys) {
      if (!first && k.x == previous.x && k.y == previous.y) continue;
      first = false;
      previous = k;
      const std::int64_t cx = k.x - e.first.x, cy = k.y - e.first.y;
      if (cx < 0 || cy < 0 || cx >= e.width || cy >= e.height) continue;
      const auto i = static_cast<std::size_t>(cy * e.width + cx);
      ++e.rays[i];
      ++(los ? e.los : e.blocked)[i];
    }
  }

  VoxelMap& map_;
  OctomapGrid grid_;
  float initial_;
  ColumnEvidence* evidence_;
  std::vector<std::vector<VoxelKey>> chunk_keys_;
  std::vector<std::vector<std::uint32_t>> chunk_lengths_;
  std::vector<std::uint32_t> ray_first_, slots_, globals_;
  std::vector<std::uint32_t> local_of_;  // per global slot: batch slot + 1, or 0
};

float octomap_update(const VoxelRay& ray, const UpdateSettings& s) {
  const OctomapParameters& p = s.octomap;
  if (!s.soft) return (ray.log_ratio >= 0.0f ? p.miss : p.hit) * ray.weight;
  const float los = 1.0f / (1.0f + std::exp(-ray.log_ratio));
  return (los * p.miss + (1.0f - los) * p.hit) * ray.weight;
}

}  // namespace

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
}

UpdateStats accumulate_rays(VoxelMap& map, std::span<const VoxelRay> rays,
                            const UpdateSettings& settings, kernels::VoxelRayKernel& kernel,
                            ColumnEvidence* evidence, Progress* progress) {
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
  std::vector<std::uint32_t> touched;
  std::vector<std::uint8_t> is_touched;
  // Per batch.
  std::vector<float> belief, update, ratio_minus_one, weight;
  std::vector<std::int64_t> local_delta;

  for (int pass = 0; pass < passes; ++pass) {
    BatchBuilder builder(map, settings.initial_log_odds(), pass == 0 ? evidence : nullptr);
    for (std::size_t first = 0; first < rays.size(); first += settings.batch_rays) {
      const auto batch_rays =
          rays.subspan(first, std::min(settings.batch_rays, rays.size() - first));
      auto t = Clock::now();
      builder.build(batch_rays);
      stats.traverse_seconds += seconds_since(t);
      const auto globals = builder.globals();
      const kernels::VoxelRayBatch batch = builder.batch();
      stats.voxel_updates += batch.slots.size();
      std::span<float> values = map.bricks.values();
      belief.resize(globals.size());
      for (std::size_t u = 0; u < globals.size(); ++u) belief[u] = values[globals[u]];

      t = Clock::now();
      if (noisy) {
        ratio_minus_one.resize(batch_rays.size());
        weight.resize(batch_rays.size());
        for (std::size_t r = 0; r < batch_rays.size(); ++r) {
          ratio_minus_one[r] =
              static_cast<float>(std::exp(static_cast<double>(batch_rays[r].log_ratio)) - 1.0);
          weight[r] = batch_rays[r].weight * pass_weight;
        }
        local_delta.assign(globals.size(), 0);
        kernel.noisy_or(batch, {ratio_minus_one, weight}, belief, local_delta);
        stats.kernel_seconds += seconds_since(t);
        t = Clock::now();
        // The batch's deltas, summed exactly, move the beliefs the next batch sees.
        const double lo = map.clamp_min, hi = map.clamp_max;
        for (std::size_t u = 0; u < globals.size(); ++u) {
          const double v = static_cast<double>(belief[u]) + static_cast<double>(local_delta[u]) /
                                                                static_cast<double>(kVoxelFixedOne);
          values[globals[u]] = static_cast<float>(std::clamp(v, lo, hi));
        }
      } else {
        update.resize(batch_rays.size());
        for (std::size_t r = 0; r < batch_rays.size(); ++r)
          update[r] = octomap_update(batch_rays[r], settings);
        kernel.octomap(batch, update, map.clamp_min, map.clamp_max, belief);
        stats.kernel_seconds += seconds_since(t);
        t = Clock::now();
        for (std::size_t u = 0; u < globals.size(); ++u) values[globals[u]] = belief[u];
      }
      if (pass == 0) {
        if (is_touched.size() < map.bricks.slots()) is_touched.resize(map.bricks.slots(), 0);
        for (const std::uint32_t g : globals)
          if (!is_touched[g]) {
            is_touched[g] = 1;
            touched.push_back(g);
          }
      }
      stats.apply_seconds += seconds_since(t);
      if (progress != nullptr) progress->advance(batch_rays.size());
    }
  }
  stats.voxels_touched = touched.size();
  return stats;
}

}  // namespace umbra::voxel
