#pragma once
// One x/y tile of a voxel map as a file (docs/formats.md, "umbra voxel tiles"): a 56-byte
// header with its own CRC-32, then the tile's uniform bricks and its dense bricks, each sorted
// by brick key, under a CRC-32 of the payload. A dense brick stores its known-voxel mask and
// the values of its known voxels only, so one map's tile has one encoding whatever order its
// bricks were made in. A tile is 32 x
// 32 bricks of the map's x/y plane (256 x 256 voxels) and every height.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "voxel/brick_map.hpp"

namespace umbra::voxel {

inline constexpr std::uint32_t kTileBricks = 32;  // bricks per tile side
inline constexpr std::uint16_t kTileFormatVersion = 1;

struct TileId {
  std::uint32_t x = 0, y = 0;  // brick index / kTileBricks
  friend bool operator==(const TileId&, const TileId&) = default;
  std::uint64_t packed() const { return (std::uint64_t{y} << 32) | x; }
  static TileId unpack(std::uint64_t v) {
    return {static_cast<std::uint32_t>(v), static_cast<std::uint32_t>(v >> 32)};
  }
};
inline TileId tile_of(BrickMap::BrickKey key) {
  return {BrickMap::brick_x(key) / kTileBricks, BrickMap::brick_y(key) / kTileBricks};
}

// The bricks of one tile within a brick map.
struct TileBricks {
  std::vector<std::uint32_t> dense;         // brick indices
  std::vector<BrickMap::BrickKey> uniform;  // keys
};
// Every tile holding bricks of `map`, by TileId::packed().
std::unordered_map<std::uint64_t, TileBricks> group_by_tile(const BrickMap& map);
// The voxels of `bricks` whose log-odds are >= 0.
std::uint64_t occupied_voxels(const BrickMap& map, const TileBricks& bricks);

struct TileSummary {
  TileId tile;
  std::uint64_t known_voxels = 0, dense = 0, uniform = 0;
  std::uint32_t crc32 = 0;            // of the whole file
  std::uint64_t occupied_voxels = 0;  // log-odds >= 0 (counted by encode_tile only)
};

// The file of tile `tile` holding `bricks` of `map`. `with_touched` keeps the run's touched
// masks (working tiles paged out during a run; a finished map has none).
std::string encode_tile(const BrickMap& map, TileId tile, const TileBricks& bricks,
                        bool with_touched, TileSummary* summary = nullptr);
// The same into `file`, whose room is reused (a tile is tens of megabytes: a fresh string per
// tile is fresh pages for the kernel to zero).
void encode_tile_into(std::string& file, const BrickMap& map, TileId tile, const TileBricks& bricks,
                      bool with_touched, TileSummary* summary = nullptr);

// Inserts the bricks of a tile file into `into`; throws naming `source` (and the byte offset)
// for a wrong magic, an unknown version, a checksum mismatch, a truncated file or bricks
// outside the tile. `expected`, when given, must be the tile's id.
TileSummary decode_tile(std::string_view bytes, const std::string& source, BrickMap& into,
                        const TileId* expected = nullptr);

std::uint32_t crc32_of(std::string_view bytes);
std::string read_whole_file(const std::filesystem::path& path);

}  // namespace umbra::voxel
