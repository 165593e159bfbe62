#include "voxel/rank_job.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <string_view>

#include "core/error.hpp"

namespace umbra::voxel {
namespace {

std::vector<std::uint64_t> widened(const std::vector<std::uint32_t>& v) {
  return {v.begin(), v.end()};
}

}  // namespace

void agree_on_error(RankGroup& group, const std::string& error) {
  std::vector<std::uint64_t> failed{error.empty() ? 0u : 1u};
  group.sum(failed);
  if (failed[0] == 0) return;
  // Rank 0 says the first failed rank's error (naming that rank when it is not itself).
  const std::vector<std::string> errors = group.gather(error);
  for (std::size_t k = 0; k < errors.size(); ++k)
    if (!errors[k].empty())
      throw AgreedInputError(
          k == 0 ? errors[k] : fmt::format("{} (on rank {} of {})", errors[k], k, group.size()));
  throw AgreedInputError(error);  // not rank 0: it says it
}

void drop_other_ranks_tiles(BrickMap& bricks, const TileSharding& tiles) {
  std::vector<std::uint32_t> dense;
  std::vector<BrickMap::BrickKey> uniform;
  bricks.for_each_dense([&](BrickMap::BrickKey key, std::uint32_t brick) {
    if (!tiles.owns(tile_of(key))) dense.push_back(brick);
  });
  bricks.for_each_uniform([&](BrickMap::BrickKey key, const BrickMap::Uniform&) {
    if (!tiles.owns(tile_of(key))) uniform.push_back(key);
  });
  for (const std::uint32_t brick : dense) bricks.erase_brick(brick);
  for (const BrickMap::BrickKey key : uniform) bricks.erase_uniform(key);
}

void merge_ranks(VoxelMap& map, ColumnEvidence* evidence, const TileSharding& tiles,
                 RankGroup& group, VoxelSummary& s, bool gather_tiles, std::uint64_t own_peak_rss) {
  // The other ranks send their tiles (the encoding is canonical: a tile's file does not depend
  // on the order its bricks were made in); rank 0 keeps its own bricks where they are.
  std::string bytes;
  if (gather_tiles && group.rank() != 0)
    map.store->for_each_tile(map.bricks, [&](TileId t, const BrickMap& b, const TileBricks& tb) {
      if (!tiles.owns(t)) return;  // a tile of a continued map that another rank holds
      const std::string tile = encode_tile(b, t, tb, /*with_touched=*/false);
      const std::uint64_t n = tile.size();
      bytes.append(reinterpret_cast<const char*>(&n), sizeof n);
      bytes += tile;
    });
  std::vector<std::string> parts;
  if (gather_tiles) parts = group.gather(bytes);
  bytes = {};
  if (evidence != nullptr)
    for (std::vector<std::uint32_t>* counts :
         {&evidence->rays, &evidence->los, &evidence->blocked}) {
      std::vector<std::uint64_t> wide = widened(*counts);
      group.sum(wide);
      std::copy(wide.begin(), wide.end(), counts->begin());
    }
  // The counters summed over the ranks, packed and unpacked through one list; then each
  // rank's peak RSS, of which the largest is kept.
  std::uint64_t sent = group.bytes_sent(), map_bytes = map.bricks.memory_bytes();
  std::uint64_t* const summed[] = {&s.inputs,
                                   &s.rays,
                                   &s.rays_outside,
                                   &s.missing_signals,
                                   &s.own_sigma_inputs,
                                   &s.update.voxel_updates,
                                   &s.update.voxels_touched,
                                   &s.ray_copies,
                                   &sent,
                                   &map_bytes};
  constexpr std::size_t kSummed = std::size(summed);
  std::vector<std::uint64_t> counts(kSummed + static_cast<std::size_t>(group.size()), 0);
  for (std::size_t k = 0; k < kSummed; ++k) counts[k] = *summed[k];
  counts[kSummed + static_cast<std::size_t>(group.rank())] = own_peak_rss;
  group.sum(counts);
  for (std::size_t k = 0; k < kSummed; ++k) *summed[k] = counts[k];
  s.communication_bytes = sent;
  s.map_bytes = map_bytes;
  s.peak_rss_bytes = *std::max_element(counts.begin() + kSummed, counts.end());
  if (group.rank() != 0) return;
  for (std::size_t k = 1; k < parts.size(); ++k) {
    const std::string& part = parts[k];
    const std::string source = fmt::format("the tiles of rank {}", k);
    for (std::size_t o = 0; o < part.size();) {
      std::uint64_t n = 0;
      if (part.size() - o < sizeof n) fail("voxel: {} end inside a tile's length", source);
      std::memcpy(&n, part.data() + o, sizeof n);
      o += sizeof n;
      if (part.size() - o < n) fail("voxel: {} end inside a tile", source);
      decode_tile(std::string_view(part).substr(o, n), source, map.bricks);
      o += n;
    }
    parts[k] = {};
  }
}

MapDirSummary write_rank_tiles(const VoxelMap& map, const std::filesystem::path& dir,
                               const TileSharding& tiles, RankGroup& group) {
  const std::vector<MapTileEntry> mine =
      write_voxel_map_tiles(map, dir, [&](TileId id) { return tiles.owns(id); });
  static_assert(std::is_trivially_copyable_v<MapTileEntry>);
  const std::vector<std::string> parts = group.gather(
      std::string(reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(MapTileEntry)));
  if (group.rank() != 0) return {};
  std::vector<MapTileEntry> all;
  for (const std::string& part : parts) {
    const std::size_t first = all.size();
    all.resize(first + part.size() / sizeof(MapTileEntry));
    std::memcpy(all.data() + first, part.data(),
                part.size() / sizeof(MapTileEntry) * sizeof(MapTileEntry));
  }
  return write_voxel_map_manifest(map, dir, std::move(all));
}

std::string tile_names(const std::vector<TileId>& tiles) {
  if (tiles.empty()) return "none (more ranks than the box has tiles)";
  std::string names;
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    if (i == 8) return names + fmt::format(" and {} more", tiles.size() - i);
    names += fmt::format("{}{}_{}", i ? ", " : "", tiles[i].x, tiles[i].y);
  }
  return names;
}

}  // namespace umbra::voxel
