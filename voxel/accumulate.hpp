#pragma once
// Accumulating rays into a voxel map: each batch of rays is traversed (OctoMap's DDA, in
// parallel), its voxels are numbered, and the backend's VoxelRayKernel applies the update rule.
// `noisy-or` runs passes over the rays: each pass computes every ray's deltas against the
// beliefs frozen at its start and sets belief = (the map before these rays) + the sum of the
// deltas, in fixed point — so the result is the same at any thread count, batch size, ray order
// and backend. `octomap` applies each ray in order with OctoMap's clamping, bit for bit.
#include <cstdint>
#include <span>
#include <vector>

#include "kernels/voxel_ray_kernel.hpp"
#include "voxel/octomap_update.hpp"
#include "voxel/ranks.hpp"
#include "voxel/rays.hpp"
#include "voxel/voxel_map.hpp"

namespace umbra {
class Progress;
}

namespace umbra::voxel {

struct UpdateSettings {
  UpdateRule rule = UpdateRule::noisy_or;
  bool soft = false;  // octomap: scale hit and miss by the ray's P(blocked) and P(LOS)
  OctomapParameters octomap;
  // noisy-or: passes over the rays, the occupancy of a voxel no ray has crossed before, and
  // the clamping of its log-odds.
  int passes = 3;
  double prior_occupancy = 0.01;
  double noisy_or_clamp = 6.9;  // log-odds +-6.9: P 0.001 .. 0.999
  std::size_t batch_rays = std::size_t{1} << 16;

  void validate() const;  // throws naming the flag
  float initial_log_odds() const;
};

// The octomap rule's log-odds change for every voxel the ray crosses: OctoMap's miss for a ray
// the sensor model calls free, its hit for a blocked one (scaled by P(LOS) and P(blocked) with
// `soft`), times the ray's weight.
float octomap_ray_update(const VoxelRay& ray, const UpdateSettings& settings);

// Rays through each voxel column of the map's box (the height raster's pixels): all, those the
// sensor model calls LOS (P >= 0.5) and the others. Counted once per ray (in the first pass).
struct ColumnEvidence {
  VoxelKey first;             // key of column (0, 0): the box's lower corner
  int width = 0, height = 0;  // columns along x and y
  std::vector<std::uint32_t> rays, los, blocked;
  // Sized to the map's box; refuses a box of more than 4·10^8 columns.
  void reset(const VoxelMap& map);
  // One ray passing through the column of `key` (nothing outside the box).
  void count(const VoxelKey& key, bool ray_is_los) {
    const std::int64_t cx = key.x - first.x, cy = key.y - first.y;
    if (cx < 0 || cy < 0 || cx >= width || cy >= height) return;
    const auto c = static_cast<std::size_t>(cy * width + cx);
    ++rays[c];
    ++(ray_is_los ? los : blocked)[c];
  }
};

struct UpdateStats {
  std::uint64_t rays = 0;
  std::uint64_t voxel_updates = 0;  // ray-voxel incidences applied, over every pass
  std::uint64_t voxels_touched = 0;
  int passes = 0;
  double traverse_seconds = 0, kernel_seconds = 0, apply_seconds = 0;
  // Noisy-OR batches over a map larger than the budget, built tile group by tile group
  // (voxel/tile_groups.hpp): group builds (two a group with rays and batch), the most groups a
  // batch had.
  std::uint64_t tile_group_builds = 0;
  std::size_t most_tile_groups = 0;
  void add(const UpdateStats& other);
};

// A run split over ranks (voxel/ranks.hpp): the rays are those this rank holds, `index` their
// places in the whole run's ray order (the batches are the run's: every rank walks all of
// them), and the voxels of other ranks' tiles are dropped.
struct RankShare {
  const TileSharding* tiles = nullptr;
  std::span<const std::uint64_t> index;
  std::uint64_t total_rays = 0;
  RankGroup* group = nullptr;
};

// Applies `rays` to `map` (its rule and clamping set from `settings`). Under a budget
// (map.store's), a noisy-OR batch whose tiles would not fit it is applied tile group by tile
// group (voxel/tile_groups.hpp): the same values, the bricks in memory near the budget. `evidence`,
// when given, is added to; `progress` advances by a ray per ray and pass (of the whole run's, with
// a share).
UpdateStats accumulate_rays(VoxelMap& map, std::span<const VoxelRay> rays,
                            const UpdateSettings& settings, kernels::VoxelRayKernel& kernel,
                            ColumnEvidence* evidence, Progress* progress,
                            const RankShare* share = nullptr);

}  // namespace umbra::voxel
