#pragma once
// umbra's own voxel map format (docs/formats.md, "umbra voxel map"): a directory NAME.uvx
// holding manifest.json (format, version, frame, rule, clamping, and every tile with its file,
// size, CRC-32 and voxel count) and tiles/X_Y_CRC.uvt (voxel/tile_file.hpp). It has no
// OctoMap key limit (+-2^23 voxels per axis) and collapses uniform bricks. Writing never
// damages the map already there: tile files are new names (their CRC is in the name), the
// manifest is replaced by a rename, and only then are tiles no manifest names removed.
#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <vector>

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

// The same in steps, for ranks writing their own tiles of one map (voxel/ranks.hpp): the
// checks on `dir` (before anything is written), the tiles `keep` accepts (all when empty), then,
// once every tile is written, the manifest naming all of them and the removal of the tiles of
// an earlier map that it does not name.
struct MapTileEntry {
  std::uint32_t x = 0, y = 0, crc32 = 0;
  std::uint64_t bytes = 0, known_voxels = 0, dense = 0, uniform = 0, occupied_voxels = 0;
};
void prepare_voxel_map_dir(const std::filesystem::path& dir);
// Undoes a write of the map at `dir` that does not finish (an error thrown through it): the
// tile files it added go, and `dir` itself when it did not exist before; a manifest already
// there and the tiles it names are left as they were. commit() once the new manifest is written.
class MapDirWrite {
 public:
  explicit MapDirWrite(std::filesystem::path dir);
  ~MapDirWrite();
  MapDirWrite(const MapDirWrite&) = delete;
  MapDirWrite& operator=(const MapDirWrite&) = delete;
  void commit() { committed_ = true; }

 private:
  std::filesystem::path dir_;
  bool existed_ = false;
  std::set<std::filesystem::path> before_;  // the tile files already there
  bool committed_ = false;
};
// One tile (`members` of `bricks`) written into `dir`/tiles, its CRC in its name (a file of that
// name already holding these bytes is kept); `buffer` holds its encoding, its room reused.
MapTileEntry write_voxel_map_tile(const BrickMap& bricks, TileId id, const TileBricks& members,
                                  const std::filesystem::path& dir, std::string& buffer);
std::vector<MapTileEntry> write_voxel_map_tiles(const VoxelMap& map,
                                                const std::filesystem::path& dir,
                                                const std::function<bool(TileId)>& keep);
MapDirSummary write_voxel_map_manifest(const VoxelMap& map, const std::filesystem::path& dir,
                                       std::vector<MapTileEntry> entries);

// Opens the map at `dir` into `map`, whose volume gives the resolution and origin the map must
// have: `lazy`, its tiles are read when a ray first reaches them; else all at once.
void open_voxel_map_dir(const std::filesystem::path& dir, VoxelMap& map, bool lazy);

}  // namespace umbra::voxel
