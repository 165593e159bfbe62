#include "kernels/cpu/voxel_rays.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <vector>

#include "kernels/voxel_common.h"

namespace umbra::kernels {
namespace {

class CpuVoxelRayKernel final : public VoxelRayKernel {
 public:
  void noisy_or(const VoxelRayBatch& batch, const NoisyOrRays& rays, std::span<const float> belief,
                std::span<std::int64_t> delta) override {
    const std::size_t n = batch.slots.size();
    incidence_delta_.resize(n);
    softplus_.resize(n);
    // Rays in parallel, each voxel's delta into its own incidence: no write conflicts.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, batch.rays(), 256),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t r = range.begin(); r != range.end(); ++r)
                          ray_deltas(batch, rays, belief, r);
                      });
    // The sum per voxel, in integers: any order gives the same.
    for (std::size_t i = 0; i < n; ++i) delta[batch.slots[i]] += incidence_delta_[i];
  }

  void octomap(const VoxelRayBatch& batch, std::span<const float> update, float clamp_min,
               float clamp_max, std::span<float> belief) override {
    for (std::size_t r = 0; r < batch.rays(); ++r) {
      const float u = update[r];
      for (std::uint32_t i = batch.ray_first[r]; i < batch.ray_first[r + 1]; ++i) {
        float& v = belief[batch.slots[i]];
        v += u;
        if (v < clamp_min)
          v = clamp_min;
        else if (v > clamp_max)
          v = clamp_max;
      }
    }
  }

 private:
  void ray_deltas(const VoxelRayBatch& batch, const NoisyOrRays& rays,
                  std::span<const float> belief, std::size_t r) {
    const std::uint32_t first = batch.ray_first[r], last = batch.ray_first[r + 1];
    float sum = 0.0f;  // in crossing order, as the shader sums it
    for (std::uint32_t i = first; i < last; ++i) {
      softplus_[i] = umbra_softplus(belief[batch.slots[i]]);
      sum += softplus_[i];
    }
    const float ratio_minus_one = rays.ratio_minus_one[r], weight = rays.weight[r];
    for (std::uint32_t i = first; i < last; ++i)
      incidence_delta_[i] = umbra_noisy_or_delta(sum - softplus_[i], ratio_minus_one, weight);
  }

  // Per incidence, reused across batches.
  std::vector<std::int32_t> incidence_delta_;
  std::vector<float> softplus_;
};

}  // namespace

std::unique_ptr<VoxelRayKernel> make_cpu_voxel_ray_kernel() {
  return std::make_unique<CpuVoxelRayKernel>();
}

}  // namespace umbra::kernels
