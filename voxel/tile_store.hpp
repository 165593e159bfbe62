#pragma once
// Keeps a voxel map's bricks within a memory budget by x/y tiles (voxel/tile_file.hpp): between
// ray batches it collapses uniform bricks now and then and, over the budget, writes the least
// recently used tiles to a swap directory and forgets them; a batch that reaches a tile on disk
// reads it back before it creates any brick there. The tiles of an existing map (umbra's own
// format, voxel/voxel_map_dir.hpp) are read the same way, when first reached. A batch reads and
// writes only its own voxels, so the map is the same bytes whatever was on disk meanwhile.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <unordered_map>
#include <vector>

#include "voxel/brick_map.hpp"
#include "voxel/tile_file.hpp"

namespace umbra::voxel {

class TileStore {
 public:
  // `budget_bytes` 0: no budget (nothing is paged out). Swap files go to a fresh directory
  // under `swap_root` (empty: the system's temporary directory).
  explicit TileStore(std::size_t budget_bytes = 0, std::filesystem::path swap_root = {});
  ~TileStore();  // removes the swap directory
  TileStore(const TileStore&) = delete;
  TileStore& operator=(const TileStore&) = delete;

  std::size_t budget_bytes() const { return budget_; }
  // A tile of an existing map, read when a ray first reaches it (its file's CRC-32 checked).
  void add_backing(TileId tile, std::filesystem::path file, std::uint32_t crc32,
                   std::uint64_t known_voxels, std::uint64_t dense, std::uint64_t uniform);

  // Numbers the next batch (bricks it uses are stamped with it).
  std::uint32_t next_batch() { return ++batch_; }
  // Between batches: collapses uniform bricks when the dense ones have doubled since the last
  // time and, over the budget, pages tiles out down to 3/4 of it.
  void between_batches(BrickMap& bricks);
  // After the last batch of a table: collapses every uniform brick, then fits the budget.
  void after_batches(BrickMap& bricks);
  // Pages out the least recently used tiles for which keep() is false until the bricks in
  // memory take at most `target` bytes (or no such tile is left): room for the next part of a
  // batch that is built tile group by tile group.
  void make_room(BrickMap& bricks, std::size_t target, const std::function<bool(TileId)>& keep);
  // After a tile group's part of a batch: its bricks counted into the peak, and a warning (once)
  // when a group alone exceeds the budget (a tile is the least that pages out).
  void after_group(const BrickMap& bricks);
  // The bytes of each tile's bricks as the budget counts them, in memory or on disk (by
  // TileId::packed(); tiles without bricks are absent).
  std::unordered_map<std::uint64_t, std::size_t> tile_bytes(const BrickMap& bricks) const;
  // Reads the tiles on disk that hold any of these bricks.
  void load_tiles_of(std::span<const BrickMap::BrickKey> keys, BrickMap& bricks);
  void load_all(BrickMap& bricks);
  bool has_tiles_on_disk() const { return !on_disk_.empty(); }
  // The tiles on disk (by TileId::packed()), and one of them read into `into` without
  // forgetting it (false when `tile` is not on disk); concurrent calls may read different tiles.
  std::vector<std::uint64_t> tiles_on_disk() const;
  bool read_tile_copy(TileId tile, BrickMap& into) const;

  // Over the map, in memory or on disk.
  std::uint64_t known_voxels(const BrickMap& bricks) const;
  std::uint64_t dense_bricks(const BrickMap& bricks) const;
  std::uint64_t uniform_bricks(const BrickMap& bricks) const;
  // The bytes of the bricks in memory, as the budget counts them; of so many bricks.
  static std::size_t resident_bytes(const BrickMap& bricks);
  static std::size_t brick_bytes(std::size_t dense, std::size_t uniform);

  // f(tile, map, bricks) for every tile of the map in (y, x) order: a tile in memory from
  // `bricks` itself, a tile on disk read into a scratch map (one at a time).
  void for_each_tile(
      const BrickMap& bricks,
      const std::function<void(TileId, const BrickMap&, const TileBricks&)>& f) const;
  // The same calls, tiles in parallel (f is called concurrently for different tiles, in no
  // particular order): for encoding and writing tiles, which are independent.
  void for_each_tile_concurrently(
      const BrickMap& bricks,
      const std::function<void(TileId, const BrickMap&, const TileBricks&)>& f) const;

  struct Stats {
    std::uint64_t tiles_paged_out = 0, tiles_read = 0, bytes_written = 0, bytes_read = 0;
    std::uint64_t bricks_collapsed = 0;
    std::size_t peak_resident_bytes = 0;
  };
  const Stats& stats() const { return stats_; }

 private:
  struct OnDisk {
    std::filesystem::path file;
    std::uint32_t crc32 = 0;
    std::uint64_t known_voxels = 0, dense = 0, uniform = 0;
    bool swap = false;  // a working tile of this run (removed once read back)
  };
  // Decodes the tile file into `into`, its CRC checked against the one recorded; its bytes.
  static std::size_t read_tile(const OnDisk& entry, TileId id, BrickMap& into);
  void visit_tiles(const BrickMap& bricks, bool concurrently,
                   const std::function<void(TileId, const BrickMap&, const TileBricks&)>& f) const;
  void load(std::uint64_t tile, BrickMap& bricks);
  void page_out(BrickMap& bricks);
  void collapse(BrickMap& bricks);  // collapses the uniform bricks, counted
  // Pages out tiles, least recently used first, until the bricks in memory take at most
  // `target` bytes; never those keep() wants, nor, with `spare_last_batch`, those of the last
  // batch after the first.
  void evict(BrickMap& bricks, std::size_t target, const std::function<bool(TileId)>& keep,
             bool spare_last_batch);
  const std::filesystem::path& swap_dir();

  std::size_t budget_;
  std::filesystem::path swap_root_, swap_dir_;
  std::unordered_map<std::uint64_t, OnDisk> on_disk_;  // by TileId::packed()
  std::uint32_t batch_ = 0;
  std::size_t dense_after_collapse_ = 0;
  Stats stats_;
  bool warned_ = false;
};

}  // namespace umbra::voxel
