#pragma once
// A voxel occupancy map: the brick map of log-odds, where it lies and how it was updated.
#include <memory>
#include <string>

#include "voxel/brick_map.hpp"
#include "voxel/map_volume.hpp"
#include "voxel/octomap_ray.hpp"
#include "voxel/tile_store.hpp"

namespace umbra::voxel {

enum class UpdateRule {
  octomap,   // OctoMap's inverse sensor model along the whole ray (hit or miss per voxel)
  noisy_or,  // the exact marginal of "blocked iff some voxel on the ray is occupied"
};
const char* to_string(UpdateRule rule);

struct VoxelMap {
  MapVolume volume;
  BrickMap bricks;  // the bricks in memory
  // Where the others are (tiles paged out under a memory budget, or not yet read from an
  // existing map); a store without a budget only collapses uniform bricks.
  std::unique_ptr<TileStore> store = std::make_unique<TileStore>();
  UpdateRule rule = UpdateRule::noisy_or;
  // The log-odds range of the values (OctoMap's clamping thresholds in octomap mode).
  float clamp_min = 0, clamp_max = 0;

  OctomapGrid grid() const { return OctomapGrid(volume.resolution); }
  // The key of the box's lower corner (the first voxel column of a height raster).
  VoxelKey min_key() const;
  VoxelKey max_key() const;

  // Over the whole map, in memory or on disk.
  std::uint64_t known_voxels() const { return store->known_voxels(bricks); }
};

}  // namespace umbra::voxel
