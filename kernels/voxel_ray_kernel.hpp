#pragma once
// The voxel ray accumulation family: a batch of rays, each already traversed into the voxels it
// crosses (the traversal is OctoMap's DDA, voxel/octomap_ray.hpp, and runs once per batch on
// the host), applied to the beliefs of those voxels. The voxels of a batch are numbered 0..U-1
// (slots); a ray lists its slots in the order it crosses them. The CPU implementation is the
// reference; the Vulkan one gives the same bits (tests/test_voxel_parity.cpp).
#include <cstdint>
#include <functional>
#include <span>

#include "kernels/kernel_family.hpp"

namespace umbra::kernels {

// When W host workers share a batch, the worker that owns a slot: runs of 2^15 slots (64 bricks
// of the voxel map) dealt round robin, so that each worker's voxels lie in whole cache lines and
// pages, and a batch whose voxels crowd one part of the slots still spreads over the workers.
class VoxelSlotOwner {
 public:
  explicit VoxelSlotOwner(std::size_t workers)
      : workers_(workers), mask_((workers & (workers - 1)) == 0 ? workers - 1 : 0) {}
  std::size_t operator()(std::uint32_t slot) const {
    const std::size_t run = slot >> 15;
    return mask_ != 0 || workers_ == 1 ? run & mask_ : run % workers_;  // no division for 2^k
  }
  std::size_t workers() const { return workers_; }

 private:
  std::size_t workers_, mask_;
};

// A numbered batch's incidences grouped by the worker owning their voxel (VoxelSlotOwner on the
// map's slots, the numbering giving each worker's voxels a range of their own), each group in
// batch order (rays in order, a ray's voxels in crossing order): each incidence's position in
// the batch's `slots`. What a worker applies, without scanning the others' incidences.
struct VoxelIncidenceBins {
  std::span<const std::uint32_t> first;      // workers + 1 offsets into `positions`
  std::span<const std::uint32_t> positions;  // each incidence's index in `slots`
  std::size_t workers() const { return first.empty() ? 0 : first.size() - 1; }
};

// One worker's share of a chunk of a batch on the map's own slots: the incidences of the voxels
// it owns (VoxelSlotOwner), each with its ray. Every incidence of one voxel is in one run of
// each chunk, in ray order.
struct VoxelIncidenceRun {
  std::span<const std::uint32_t> slots, rays;
};

struct VoxelRayBatch {
  std::span<const std::uint32_t> ray_first;  // rays + 1 offsets into `slots`
  std::span<const std::uint32_t> slots;      // the voxels each ray crosses, in crossing order
  VoxelIncidenceBins bins{};                 // optional: the same incidences by owning worker
  // A batch on the map's own slots, for a host kernel (`slots` then empty): chunk c's run of
  // worker t is runs[c * run_workers + t]; a worker applies its runs in chunk order.
  std::span<const VoxelIncidenceRun> runs{};
  std::size_t run_workers = 0;
  std::size_t rays() const { return ray_first.empty() ? 0 : ray_first.size() - 1; }
};

struct NoisyOrRays {
  std::span<const float> ratio_minus_one;  // per ray: P(z | free) / P(z | blocked) - 1
  std::span<const float> weight;           // per ray: 1, or 1/P for P position samples
};

// Between the two halves of a noisy-OR batch: every ray's fixed-point softplus sum over the
// voxels the batch holds (umbra_ray_sum_add), to be replaced in place by the sum over the
// whole ray, where other processes (voxel/ranks.hpp) or other tile groups of the same batch
// (voxel/tile_groups.hpp) hold other parts of it. False: only the sums were wanted (the deltas
// are not computed).
using RaySumExchange = std::function<bool(std::span<std::uint32_t> sums)>;

class VoxelRayKernel {
 public:
  static constexpr KernelFamily kFamily = KernelFamily::voxel_rays;
  virtual ~VoxelRayKernel() = default;

  // Noisy-OR: every ray's delta of each of its voxels against the frozen log-odds `belief`
  // (per slot), in fixed point (kVoxelFixedOne per unit, kernels/voxel_common.h), added to
  // `delta` (per slot). Integer sums: the result does not depend on ray order or threads.
  // `exchange`, when given, completes the rays' sums before any delta is computed (it is called
  // once per call, even for a batch without rays); when it returns false, `delta` is not
  // touched (it may be empty).
  virtual void noisy_or(const VoxelRayBatch& batch, const NoisyOrRays& rays,
                        std::span<const float> belief, std::span<std::int64_t> delta,
                        const RaySumExchange* exchange) = 0;

  // True when octomap() may be handed the map's own slots and values (the whole map, no
  // numbering of the batch's voxels): a host implementation. A device one wants the batch's.
  virtual bool indexes_whole_map() const { return false; }

  // OctoMap's rule: adds `update[r]` to the log-odds of every voxel ray r crosses, clamping to
  // [clamp_min, clamp_max] after each addition, each voxel's additions in ray order (what a
  // serial loop over rays gives, bit for bit).
  virtual void octomap(const VoxelRayBatch& batch, std::span<const float> update, float clamp_min,
                       float clamp_max, std::span<float> belief) = 0;
};

}  // namespace umbra::kernels
