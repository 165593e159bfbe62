#pragma once
// Internal to voxel/: the noisy-OR update of one batch of rays against the beliefs frozen at its
// start (DESIGN.md), the whole batch at once, or, over a map larger than its memory budget, tile
// group by tile group (voxel/tile_groups.hpp): every ray's fixed-point softplus sum gathered over
// the groups one after the other, then each group's deltas from the whole rays' sums. Integers in,
// integers out: the same map either way, as a map split over ranks gives it (voxel/ranks.hpp).
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "kernels/voxel_ray_kernel.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/batch_builder.hpp"
#include "voxel/octomap_ray.hpp"
#include "voxel/ranks.hpp"
#include "voxel/tile_groups.hpp"

namespace umbra::voxel {

class NoisyOrBatches {
 public:
  // Completes this process's sums of a batch's rays with the other ranks' parts of the same rays,
  // in place (empty: one process).
  using CompleteSums = std::function<void(std::span<std::uint64_t> sums)>;

  // Each of a run's passes carries `pass_weight` of every ray's evidence. Times and voxel
  // updates are added to `stats`.
  NoisyOrBatches(VoxelMap& map, BatchBuilder& builder, kernels::VoxelRayKernel& kernel,
                 float pass_weight, UpdateStats& stats);

  // The batch `builder` has just built from `rays`, updated at once; `exchange` (null: none)
  // completes the rays' sums over ranks.
  void update_built(std::span<const VoxelRay> rays, const kernels::RaySumExchange* exchange);
  // The batch built and updated group by group. `evidence` (null: none) counts the rays through
  // each column once; `rank_tiles` (empty: every tile) is this rank's share of the map.
  void update_by_tile_groups(const TileGroups& groups, std::span<const VoxelRay> rays,
                             ColumnEvidence* evidence, const CompleteSums& complete_sums,
                             const std::function<bool(TileId)>& rank_tiles);

 private:
  // Where each of the batch's rays enters an x/y tile (the steps its walk had taken there) and
  // how many voxels it crosses there: a group's build walks only the pieces in its tiles
  // (OctomapRayWalk::skip: the very voxels of the whole walk), not every ray whole.
  struct RayPiece {
    TileId tile;
    OctomapRayWalk::Steps steps{};
    std::uint32_t voxels = 0;
  };
  void cut_into_pieces(std::span<const VoxelRay> rays);
  kernels::NoisyOrRays inputs(std::span<const VoxelRay> rays);
  void zero_deltas();
  void apply_deltas();
  // One tile group's part of a batch (the voxels in_group() wants of the rays `picked` of
  // `rays`), built in `room` bytes: in the first half its part of each ray's sum, added to
  // whole_sums_; in the second its deltas from the whole sums, applied.
  void update_group(const std::function<bool(TileId)>& in_group, std::size_t room,
                    const std::vector<std::uint32_t>& picked, std::span<const VoxelRay> rays,
                    bool sums_half, ColumnEvidence* evidence);

  VoxelMap& map_;
  BatchBuilder& builder_;
  kernels::VoxelRayKernel& kernel_;
  float pass_weight_;
  UpdateStats& stats_;
  std::vector<float> ratio_minus_one_, weight_;  // per ray of the kernel's call
  std::vector<std::int64_t> delta_;              // per batch slot, fixed point
  std::vector<std::uint64_t> whole_sums_;        // per ray of the batch, over the tile groups
  std::vector<std::vector<std::uint32_t>> group_picks_;  // each group's rays, for both halves
  std::vector<VoxelRay> group_rays_;
  std::vector<RayPiece> pieces_;            // the batch's, ray by ray, in walk order
  std::vector<std::uint32_t> piece_first_;  // per ray of the batch, + 1
};

}  // namespace umbra::voxel
