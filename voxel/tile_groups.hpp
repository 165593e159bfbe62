#pragma once
// A noisy-OR batch over a map larger than its memory budget is applied tile group by tile group
// (voxel/noisy_or_batches.cpp): every ray's softplus sum gathered over the groups one after the
// other, then each group's deltas from the whole sums — the same integers as the whole batch at
// once, as a map split over ranks gives them (voxel/ranks.hpp). The groups are contiguous runs, in
// row order, of the x/y tiles of the box and of the rays whose bricks, those they hold (in
// memory or on disk) and those the batch may add, and the batch's working set for their voxels
// fit a share of the budget.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <span>
#include <unordered_map>
#include <vector>

#include "voxel/rays.hpp"
#include "voxel/tile_file.hpp"
#include "voxel/voxel_map.hpp"

namespace umbra::voxel {

class TileGroups {
 public:
  // `tile_bytes`: each tile's bricks now (TileStore::tile_bytes). Each ray's voxels (its
  // Manhattan length in voxels, plus 3) are spread over the tiles along its x/y path, and
  // count kWorkingBytes each (the batch's lists and the kernel's, per incidence and per voxel).
  // `may_add_bricks`: the rays may reach voxels the map does not know yet (a first pass over
  // them), whose bricks count by an upper bound: one for every 8 of a ray's voxels, at most
  // the tile's whole volume. A tile over `room` alone is a group. `held` (empty: every tile):
  // the tiles this process holds (a rank's share); the others are estimated empty.
  static constexpr std::size_t kWorkingBytes = 128;
  TileGroups(const VoxelMap& map, const std::unordered_map<std::uint64_t, std::size_t>& tile_bytes,
             std::span<const VoxelRay> rays, bool may_add_bricks, std::size_t room,
             const std::function<bool(TileId)>& held = {});

  std::size_t size() const { return first_.size() - 1; }
  bool contains(std::size_t group, TileId t) const {
    const std::int64_t i = index(t);
    return i >= first_[group] && i < first_[group + 1];
  }
  std::size_t estimated_bytes(std::size_t group) const { return bytes_[group]; }
  // The group holding tile t; size() for a tile outside every group (beyond what the rays reach).
  std::size_t group_of(TileId t) const {
    const std::int64_t i = index(t);
    if (i < 0) return size();
    return static_cast<std::size_t>(std::upper_bound(first_.begin(), first_.end(), i) -
                                    first_.begin()) -
           1;
  }

 private:
  std::int64_t index(TileId t) const {
    const std::int64_t x = std::int64_t{t.x} - first_x_, y = std::int64_t{t.y} - first_y_;
    if (x < 0 || y < 0 || x >= tiles_x_ || y >= tiles_y_) return -1;
    return y * tiles_x_ + x;
  }

  double resolution_;
  std::int64_t first_x_ = 0, first_y_ = 0, tiles_x_ = 1, tiles_y_ = 1;
  std::vector<std::int64_t> first_;  // groups + 1 tile indices
  std::vector<std::size_t> bytes_;   // per group
};

}  // namespace umbra::voxel
