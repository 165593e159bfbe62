#pragma once
// umbra's own voxel map format (docs/formats.md, "umbra voxel map"): a directory NAME.uvx
// holding manifest.json (format, version, frame, rule, clamping, and every tile with its file,
// size, CRC-32 and voxel count) and tiles/X_Y_CRC.uvt (voxel/tile_file.hpp). It has no
// OctoMap key limit (+-2^23 voxels per axis) and collapses uniform bricks. Writing never
// damages the map already there: tile files are new names (their CRC is in the name), the
// manifest is replaced by a rename, and only then are tiles no manifest names removed.
#include <filesystem>

#include "voxel/voxel_map.hpp"

namespace umbra::voxel {

inline constexpr int kMapFormatVersion = 1;

// True for a path ending in .uvx.
bool is_voxel_map_dir(const std::filesystem::path& path);

struct MapDirSummary {
  std::uint64_t tiles = 0, known_voxels = 0, occupied_voxels = 0, dense = 0, uniform = 0;
  std::uint64_t bytes = 0;
};

// Writes every tile of `map` (in memory or on disk) and the manifest.
MapDirSummary write_voxel_map_dir(const VoxelMap& map, const std::filesystem::path& dir);

// Opens the map at `dir` into `map`, whose volume gives the resolution and origin the map must
// have: `lazy`, its tiles are read when a ray first reaches them; else all at once.
void open_voxel_map_dir(const std::filesystem::path& dir, VoxelMap& map, bool lazy);

}  // namespace umbra::voxel
