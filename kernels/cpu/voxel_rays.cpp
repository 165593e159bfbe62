#include "kernels/cpu/voxel_rays.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <vector>

#include "kernels/host_workers.hpp"
#include "kernels/voxel_common.h"

namespace umbra::kernels {
namespace {

class CpuVoxelRayKernel final : public VoxelRayKernel {
 public:
  void noisy_or(const VoxelRayBatch& batch, const NoisyOrRays& rays, std::span<const float> belief,
                std::span<std::int64_t> delta, const RaySumExchange* exchange) override {
    const std::size_t n = batch.slots.size();
    incidence_delta_.resize(n);
    // Each voxel's softplus once (a batch crosses most voxels several times).
    softplus_.resize(belief.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, belief.size(), 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t u = range.begin(); u != range.end(); ++u)
                          softplus_[u] = umbra_softplus_fixed(belief[u]);
                      });
    ray_sum_.resize(batch.rays());
    const auto each_ray = [&](auto&& f) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, batch.rays(), 256),
                        [&](const tbb::blocked_range<std::size_t>& range) {
                          for (std::size_t r = range.begin(); r != range.end(); ++r) f(r);
                        });
    };
    // Each incidence's softplus kept in its delta's place (at most 2^28: it fits), so that the
    // delta pass reads it in order instead of gathering it from the voxels again.
    each_ray([&](std::size_t r) {
      std::uint32_t sum = 0;
      for (std::uint32_t i = batch.ray_first[r]; i < batch.ray_first[r + 1]; ++i) {
        const std::uint32_t own = softplus_[batch.slots[i]];
        incidence_delta_[i] = static_cast<std::int32_t>(own);
        sum = umbra_ray_sum_add(sum, own);
      }
      ray_sum_[r] = sum;
    });
    if (exchange != nullptr && !(*exchange)(ray_sum_)) return;
    // Rays in parallel, each voxel's delta into its own incidence: no write conflicts.
    each_ray([&](std::size_t r) { ray_deltas(batch, rays, r); });
    // The sum per voxel, in integers (any order gives the same): each worker its own voxels' bin,
    // or, without bins, by ranges of voxels.
    const VoxelIncidenceBins& bins = batch.bins;
    if (bins.workers() > 0 && !bins.positions.empty()) {
      tbb::parallel_for(std::size_t{0}, bins.workers(), [&](std::size_t t) {
        for (std::uint32_t k = bins.first[t]; k < bins.first[t + 1]; ++k) {
          const std::uint32_t i = bins.positions[k];
          delta[batch.slots[i]] += incidence_delta_[i];
        }
      });
      return;
    }
    for_each_voxel_range(delta.size(), [&](std::uint32_t lo, std::uint32_t hi) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t s = batch.slots[i];
        if (s >= lo && s < hi) delta[s] += incidence_delta_[i];
      }
    });
  }

  bool indexes_whole_map() const override { return true; }

  void octomap(const VoxelRayBatch& batch, std::span<const float> update, float clamp_min,
               float clamp_max, std::span<float> belief) override {
    // Each worker applies the updates of its own voxels in ray order: a serial loop's values.
    const auto apply = [&](std::uint32_t s, std::size_t r) {
      belief[s] = umbra_octomap_add(belief[s], update[r], clamp_min, clamp_max);
    };
    if (batch.run_workers > 0) {
      const std::size_t workers = batch.run_workers;
      tbb::parallel_for(std::size_t{0}, workers, [&](std::size_t t) {
        for (std::size_t c = t; c < batch.runs.size(); c += workers) {
          const VoxelIncidenceRun& run = batch.runs[c];
          for (std::size_t k = 0; k < run.slots.size(); ++k) apply(run.slots[k], run.rays[k]);
        }
      });
      return;
    }
    if (host_worker_count() == 1) {
      for (std::size_t r = 0; r < batch.rays(); ++r)
        for (std::uint32_t i = batch.ray_first[r]; i < batch.ray_first[r + 1]; ++i)
          apply(batch.slots[i], r);
      return;
    }
    const VoxelSlotOwner owner(host_worker_count());
    tbb::parallel_for(std::size_t{0}, owner.workers(), [&](std::size_t t) {
      for (std::size_t r = 0; r < batch.rays(); ++r)
        for (std::uint32_t i = batch.ray_first[r]; i < batch.ray_first[r + 1]; ++i)
          if (owner(batch.slots[i]) == t) apply(batch.slots[i], r);
    });
  }

 private:
  // f(lo, hi) for as many disjoint ranges of voxel slots as there are workers, in parallel.
  template <class F>
  static void for_each_voxel_range(std::size_t voxels, F&& f) {
    const std::size_t parts = host_worker_count();
    tbb::parallel_for(std::size_t{0}, parts, [&](std::size_t t) {
      f(static_cast<std::uint32_t>(voxels * t / parts),
        static_cast<std::uint32_t>(voxels * (t + 1) / parts));
    });
  }

  void ray_deltas(const VoxelRayBatch& batch, const NoisyOrRays& rays, std::size_t r) {
    const std::uint32_t sum = ray_sum_[r];
    const float ratio_minus_one = rays.ratio_minus_one[r], weight = rays.weight[r];
    for (std::uint32_t i = batch.ray_first[r]; i < batch.ray_first[r + 1]; ++i)
      incidence_delta_[i] = umbra_noisy_or_delta_fixed(
          sum, static_cast<std::uint32_t>(incidence_delta_[i]), ratio_minus_one, weight);
  }

  // Reused across batches: per incidence, per voxel and per ray.
  std::vector<std::int32_t> incidence_delta_;
  std::vector<std::uint32_t> softplus_, ray_sum_;
};

}  // namespace

std::unique_ptr<VoxelRayKernel> make_cpu_voxel_ray_kernel() {
  return std::make_unique<CpuVoxelRayKernel>();
}

}  // namespace umbra::kernels
