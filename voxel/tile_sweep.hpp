#pragma once
// The octomap rule tile by tile (`umbra voxel --order tiles`, docs/voxel.md): every ray is
// walked once (OctoMap's DDA) to cut it into the pieces that cross each x/y tile of the map
// (256 x 256 voxel columns, every height), then each tile is built on its own — from the
// existing map's tile, if any, and its pieces in ray order — in a dense buffer, and written as
// the map's tile file. Each voxel gets its updates in ray order, as in the batch path
// (voxel/accumulate.hpp), so the map is the same bytes; but only the tiles being built are in
// memory, so a map far larger than the machine's memory is built in one reading of the rays.
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "voxel/accumulate.hpp"
#include "voxel/voxel_map_dir.hpp"

namespace umbra::voxel {

struct TileSweepStats {
  UpdateStats update;
  std::uint64_t pieces = 0;         // one per ray and tile it crosses
  std::uint64_t tiles = 0;          // tiles built (with rays or from the existing map)
  std::uint64_t map_bytes = 0;      // the bricks' bytes as a --memory budget counts them
  std::size_t peak_tile_bytes = 0;  // the buffers of the tiles being built at once
  std::size_t piece_bytes = 0;      // the pieces' lists
};

// Applies the octomap rule (settings.octomap, settings.soft) of `rays`, in order, to the map
// whose volume and existing tiles (map.store's, from open_voxel_map_dir) `map` holds, and
// writes every tile of the result into the .uvx directory `dir` (its manifest is the caller's:
// write_voxel_map_manifest with `tiles`). `evidence`, when given, is added to. A
// `memory_budget` (bytes, 0: none) bounds how many tiles are built at once.
TileSweepStats sweep_tiles(const VoxelMap& map, std::span<const VoxelRay> rays,
                           const UpdateSettings& settings, ColumnEvidence* evidence,
                           const std::filesystem::path& dir, std::vector<MapTileEntry>& tiles,
                           std::size_t memory_budget = 0);

}  // namespace umbra::voxel
