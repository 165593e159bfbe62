#include "voxel/tile_store.hpp"

#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "core/error.hpp"
#include "core/log.hpp"

namespace umbra::voxel {
namespace {
constexpr std::size_t kCollapseMinimum = 4096;         // dense bricks before collapsing pays
constexpr std::size_t kUniformBytes = 16 + 8 + 8 + 8;  // hash node and bucket
}  // namespace

TileStore::TileStore(std::size_t budget_bytes, std::filesystem::path swap_root)
    : budget_(budget_bytes), swap_root_(std::move(swap_root)) {}

TileStore::~TileStore() {
  if (swap_dir_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(swap_dir_, ec);
}

void TileStore::add_backing(TileId tile, std::filesystem::path file, std::uint32_t crc32,
                            std::uint64_t known_voxels, std::uint64_t dense,
                            std::uint64_t uniform) {
  on_disk_[tile.packed()] = {std::move(file), crc32, known_voxels, dense, uniform, false};
}

std::size_t TileStore::brick_bytes(std::size_t dense, std::size_t uniform) {
  return dense * BrickMap::kDenseBrickBytes + uniform * kUniformBytes;
}

std::size_t TileStore::resident_bytes(const BrickMap& bricks) {
  return brick_bytes(bricks.dense_bricks(), bricks.uniform_bricks());
}

void TileStore::collapse(BrickMap& bricks) {
  stats_.bricks_collapsed += bricks.collapse_uniform();
  dense_after_collapse_ = bricks.dense_bricks();
}

const std::filesystem::path& TileStore::swap_dir() {
  if (swap_dir_.empty()) {
    const std::filesystem::path root =
        swap_root_.empty() ? std::filesystem::temp_directory_path() : swap_root_;
    for (int attempt = 0;; ++attempt) {
      std::filesystem::path dir =
          root / fmt::format("umbra-voxel-swap-{}-{}", static_cast<long>(getpid()), attempt);
      std::error_code ec;
      if (std::filesystem::create_directories(dir, ec)) {
        swap_dir_ = std::move(dir);
        break;
      }
      if (ec || attempt > 1000)
        fail("--swap-dir {}: cannot create a swap directory there{}{}", root.string(),
             ec ? ": " : "", ec.message());
    }
  }
  return swap_dir_;
}

void TileStore::between_batches(BrickMap& bricks) {
  stats_.peak_resident_bytes = std::max(stats_.peak_resident_bytes, resident_bytes(bricks));
  if (bricks.dense_bricks() >= std::max(kCollapseMinimum, 2 * dense_after_collapse_)) {
    collapse(bricks);
  }
  if (budget_ == 0 || resident_bytes(bricks) <= budget_) return;
  collapse(bricks);
  if (resident_bytes(bricks) > budget_) page_out(bricks);
}

void TileStore::after_batches(BrickMap& bricks) {
  stats_.peak_resident_bytes = std::max(stats_.peak_resident_bytes, resident_bytes(bricks));
  collapse(bricks);
  if (budget_ > 0 && resident_bytes(bricks) > budget_) page_out(bricks);
}

void TileStore::page_out(BrickMap& bricks) {
  evict(bricks, budget_ / 4 * 3, {}, /*spare_last_batch=*/true);
  if (resident_bytes(bricks) > budget_ && !warned_)
    warned_ = true,
    log::warn(
        "voxel: one batch of rays needs {:.0f} MiB of bricks, over --memory {:.0f} MiB "
        "(the batch's tiles stay in memory)",
        resident_bytes(bricks) / 1048576.0, budget_ / 1048576.0);
}

void TileStore::make_room(BrickMap& bricks, std::size_t target,
                          const std::function<bool(TileId)>& keep) {
  stats_.peak_resident_bytes = std::max(stats_.peak_resident_bytes, resident_bytes(bricks));
  if (budget_ == 0 || resident_bytes(bricks) <= target) return;
  collapse(bricks);
  evict(bricks, target, keep, /*spare_last_batch=*/false);
}

void TileStore::after_group(const BrickMap& bricks) {
  const std::size_t resident = resident_bytes(bricks);
  stats_.peak_resident_bytes = std::max(stats_.peak_resident_bytes, resident);
  if (budget_ > 0 && resident > budget_ && !warned_)
    warned_ = true,
    log::warn(
        "voxel: one tile group of a batch needs {:.0f} MiB of bricks, over --memory {:.0f} MiB "
        "(a tile of 256 x 256 voxel columns is the least that pages out)",
        resident / 1048576.0, budget_ / 1048576.0);
}

std::unordered_map<std::uint64_t, std::size_t> TileStore::tile_bytes(const BrickMap& bricks) const {
  // Counted per brick (no member lists: this runs before every batch under a budget).
  std::unordered_map<std::uint64_t, std::size_t> bytes;
  bricks.for_each_dense([&](BrickMap::BrickKey key, std::uint32_t) {
    bytes[tile_of(key).packed()] += brick_bytes(1, 0);
  });
  bricks.for_each_uniform([&](BrickMap::BrickKey key, const BrickMap::Uniform&) {
    bytes[tile_of(key).packed()] += brick_bytes(0, 1);
  });
  for (const auto& [tile, entry] : on_disk_) bytes[tile] += brick_bytes(entry.dense, entry.uniform);
  return bytes;
}

void TileStore::evict(BrickMap& bricks, std::size_t target, const std::function<bool(TileId)>& keep,
                      bool spare_last_batch) {
  auto tiles = group_by_tile(bricks);
  struct Candidate {
    std::uint32_t used;
    std::uint64_t tile;
  };
  std::vector<Candidate> order;
  order.reserve(tiles.size());
  for (const auto& [tile, members] : tiles) {
    std::uint32_t used = 0;
    for (const std::uint32_t b : members.dense) used = std::max(used, bricks.last_used(b));
    order.push_back({used, tile});
  }
  std::sort(order.begin(), order.end(), [](const Candidate& a, const Candidate& b) {
    return a.used != b.used ? a.used < b.used : a.tile < b.tile;
  });
  std::size_t evicted = 0;
  for (const Candidate& c : order) {
    if (resident_bytes(bricks) <= target) break;
    // The last batch's tiles go only if they must.
    if (spare_last_batch && c.used == batch_ && evicted > 0) break;
    const TileId id = TileId::unpack(c.tile);
    if (keep && keep(id)) continue;
    const TileBricks& members = tiles.at(c.tile);
    TileSummary summary;
    const std::string bytes = encode_tile(bricks, id, members, /*with_touched=*/true, &summary);
    const std::filesystem::path file = swap_dir() / fmt::format("{}_{}.uvt", id.x, id.y);
    {
      std::ofstream out(file, std::ios::binary | std::ios::trunc);
      out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      out.flush();
      if (!out)
        fail("{}: cannot write a swap tile ({} bytes; is the disk full?)", file.string(),
             bytes.size());
    }
    for (const std::uint32_t b : members.dense) bricks.erase_brick(b);
    for (const BrickMap::BrickKey k : members.uniform) bricks.erase_uniform(k);
    on_disk_[c.tile] = {file,          summary.crc32,   summary.known_voxels,
                        summary.dense, summary.uniform, true};
    ++stats_.tiles_paged_out;
    stats_.bytes_written += bytes.size();
    ++evicted;
  }
}

std::size_t TileStore::read_tile(const OnDisk& entry, TileId id, BrickMap& into) {
  const std::string bytes = read_whole_file(entry.file);
  const TileSummary s = decode_tile(bytes, entry.file.string(), into, &id);
  if (s.crc32 != entry.crc32)
    fail(
        "{}: its CRC-32 {:08x} is not the {:08x} recorded for it: the tile was changed or "
        "damaged",
        entry.file.string(), s.crc32, entry.crc32);
  return bytes.size();
}

void TileStore::load(std::uint64_t tile, BrickMap& bricks) {
  const auto it = on_disk_.find(tile);
  const OnDisk entry = it->second;
  on_disk_.erase(it);
  stats_.bytes_read += read_tile(entry, TileId::unpack(tile), bricks);
  ++stats_.tiles_read;
  if (entry.swap) {
    std::error_code ec;
    std::filesystem::remove(entry.file, ec);
  }
}

void TileStore::load_tiles_of(std::span<const BrickMap::BrickKey> keys, BrickMap& bricks) {
  if (on_disk_.empty()) return;
  for (const BrickMap::BrickKey b : keys) {
    const std::uint64_t tile = tile_of(b).packed();
    if (on_disk_.count(tile) != 0) {
      load(tile, bricks);
      if (on_disk_.empty()) return;
    }
  }
}

std::vector<std::uint64_t> TileStore::tiles_on_disk() const {
  std::vector<std::uint64_t> tiles;
  tiles.reserve(on_disk_.size());
  for (const auto& [tile, entry] : on_disk_) tiles.push_back(tile);
  std::sort(tiles.begin(), tiles.end());
  return tiles;
}

bool TileStore::read_tile_copy(TileId tile, BrickMap& into) const {
  const auto it = on_disk_.find(tile.packed());
  if (it == on_disk_.end()) return false;
  read_tile(it->second, tile, into);
  return true;
}

void TileStore::load_all(BrickMap& bricks) {
  while (!on_disk_.empty()) load(on_disk_.begin()->first, bricks);
}

std::uint64_t TileStore::known_voxels(const BrickMap& bricks) const {
  std::uint64_t n = bricks.known_voxels();
  for (const auto& [tile, entry] : on_disk_) n += entry.known_voxels;
  return n;
}

std::uint64_t TileStore::dense_bricks(const BrickMap& bricks) const {
  std::uint64_t n = bricks.dense_bricks();
  for (const auto& [tile, entry] : on_disk_) n += entry.dense;
  return n;
}

std::uint64_t TileStore::uniform_bricks(const BrickMap& bricks) const {
  std::uint64_t n = bricks.uniform_bricks();
  for (const auto& [tile, entry] : on_disk_) n += entry.uniform;
  return n;
}

void TileStore::for_each_tile(
    const BrickMap& bricks,
    const std::function<void(TileId, const BrickMap&, const TileBricks&)>& f) const {
  visit_tiles(bricks, /*concurrently=*/false, f);
}

void TileStore::for_each_tile_concurrently(
    const BrickMap& bricks,
    const std::function<void(TileId, const BrickMap&, const TileBricks&)>& f) const {
  visit_tiles(bricks, /*concurrently=*/true, f);
}

void TileStore::visit_tiles(
    const BrickMap& bricks, bool concurrently,
    const std::function<void(TileId, const BrickMap&, const TileBricks&)>& f) const {
  const auto resident = group_by_tile(bricks);
  std::vector<std::uint64_t> tiles;
  tiles.reserve(resident.size() + on_disk_.size());
  for (const auto& [tile, members] : resident) tiles.push_back(tile);
  for (const auto& [tile, entry] : on_disk_) tiles.push_back(tile);
  std::sort(tiles.begin(), tiles.end());  // packed is y << 32 | x: (y, x) order
  const auto visit = [&](std::uint64_t tile) {
    const TileId id = TileId::unpack(tile);
    if (const auto it = resident.find(tile); it != resident.end()) {
      f(id, bricks, it->second);
      return;
    }
    BrickMap scratch;
    read_tile(on_disk_.at(tile), id, scratch);
    const auto members = group_by_tile(scratch);
    f(id, scratch, members.at(tile));
  };
  if (!concurrently) {
    for (const std::uint64_t tile : tiles) visit(tile);
    return;
  }
  tbb::parallel_for(std::size_t{0}, tiles.size(), [&](std::size_t i) { visit(tiles[i]); });
}

}  // namespace umbra::voxel
