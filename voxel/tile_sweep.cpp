#include "voxel/tile_sweep.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <string>

#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/progress.hpp"
#include "kernels/host_workers.hpp"
#include "kernels/voxel_common.h"

namespace umbra::voxel {
namespace {

using Clock = SteadyClock;

constexpr std::size_t kChunkRays = std::size_t{1} << 16;
constexpr int kSide = static_cast<int>(kTileBricks) * BrickMap::kBrickSide;  // voxels a tile side
constexpr int kTileShift = 8;                                                // log2(kSide)
static_assert(1 << kTileShift == kSide);
constexpr int kLayerBricks = static_cast<int>(kTileBricks * kTileBricks);
// Pieces are cut at cells of 64 x 64 voxel columns, 16 a tile, which one tile's build walks in
// parallel (they share no voxel): a map of one tile keeps every worker busy too.
constexpr int kCellShift = 6;
constexpr int kCellSide = 1 << kCellShift;
constexpr std::uint32_t kCellsPerSide = kSide / kCellSide;
constexpr std::uint32_t kCells = kCellsPerSide * kCellsPerSide;
// Whole bricks a cell: two cells never share a brick, so neither a voxel nor a word of the
// touched mask (a brick's own eight words).
static_assert(kCellSide % BrickMap::kBrickSide == 0);

// A tile's index along one axis (as tile_of(brick_key) gives it).
std::uint32_t tile_axis(AxisKey k) {
  return static_cast<std::uint32_t>((static_cast<std::int64_t>(k) + BrickMap::kAxisBias) >>
                                    kTileShift);
}
AxisKey tile_first_key(std::uint32_t t) {
  return static_cast<AxisKey>((static_cast<std::int64_t>(t) << kTileShift) - BrickMap::kAxisBias);
}
AxisKey brick_layer_key(std::int64_t layer) {
  return static_cast<AxisKey>(layer * BrickMap::kBrickSide - BrickMap::kAxisBias);
}
std::int64_t brick_layer(AxisKey z) {
  return (static_cast<std::int64_t>(z) + BrickMap::kAxisBias) >> 3;
}

// The tiles the rays reach: those of their end points' keys and between (a ray's keys change
// monotonically from its origin's to its end's, and its walk never passes the end).
struct TileGrid {
  std::uint32_t x0 = 0, y0 = 0, nx = 0, ny = 0;
  TileGrid(const OctomapGrid& grid, std::span<const VoxelRay> rays) {
    struct Bounds {
      std::uint32_t x_lo = UINT32_MAX, y_lo = UINT32_MAX, x_hi = 0, y_hi = 0;
      Bounds joined(const Bounds& o) const {
        return {std::min(x_lo, o.x_lo), std::min(y_lo, o.y_lo), std::max(x_hi, o.x_hi),
                std::max(y_hi, o.y_hi)};
      }
    };
    const Bounds b = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, rays.size(), 1 << 14), Bounds{},
        [&](const tbb::blocked_range<std::size_t>& range, Bounds part) {
          for (std::size_t i = range.begin(); i != range.end(); ++i)
            for (const auto& p : {rays[i].origin, rays[i].end}) {
              const VoxelKey k = grid.key(p);
              part = part.joined({tile_axis(k.x), tile_axis(k.y), tile_axis(k.x), tile_axis(k.y)});
            }
          return part;
        },
        [](const Bounds& a, const Bounds& c) { return a.joined(c); });
    if (b.x_lo > b.x_hi) return;  // no rays
    x0 = b.x_lo;
    y0 = b.y_lo;
    nx = b.x_hi - b.x_lo + 1;
    ny = b.y_hi - b.y_lo + 1;
  }
  std::size_t size() const { return std::size_t{nx} * ny; }
  std::uint32_t index(const VoxelKey& k) const {
    const std::uint32_t tx = tile_axis(k.x) - x0, ty = tile_axis(k.y) - y0;
    if (tx >= nx || ty >= ny)
      fail("voxel: internal error: a ray reaches voxel ({}, {}, {}) beyond its end points", k.x,
           k.y, k.z);
    return ty * nx + tx;
  }
  // The voxel's cell within its tile (0 .. kCells - 1).
  static std::uint32_t cell(const VoxelKey& k) {
    const auto local = [](AxisKey a) {
      return static_cast<std::uint32_t>(
          ((static_cast<std::int64_t>(a) + BrickMap::kAxisBias) >> kCellShift) &
          (kCellsPerSide - 1));
    };
    return local(k.y) * kCellsPerSide + local(k.x);
  }
  TileId id(std::size_t index) const {
    return {x0 + static_cast<std::uint32_t>(index % nx),
            y0 + static_cast<std::uint32_t>(index / nx)};
  }
};

// Where a ray enters a tile: its index and the steps its walk had taken there.
struct Piece {
  std::uint32_t ray = 0;
  OctomapRayWalk::Steps steps{};
};

// A chunk of rays cut into pieces, grouped by tile and cell (in ray order within each).
struct Chunk {
  std::vector<Piece> pieces;
  // Per tile and cell (tile * kCells + cell), into pieces; size tiles * kCells + 1.
  std::vector<std::uint32_t> first;
  std::int64_t layer_lo = INT64_MAX, layer_hi = INT64_MIN;  // brick layers the rays reach
  std::uint64_t incidences = 0;
};

void cut_chunk(const OctomapGrid& grid, const TileGrid& tiles, std::span<const VoxelRay> rays,
               std::size_t begin, Chunk& out) {
  struct Cut {
    std::uint32_t cell;  // tile * kCells + cell
    Piece piece;
  };
  std::vector<Cut> cuts;
  cuts.reserve(rays.size() * 3);
  AxisKey z_lo = INT32_MAX, z_hi = INT32_MIN;
  for (std::size_t r = 0; r < rays.size(); ++r) {
    OctomapRayWalk walk(grid, rays[r].origin, rays[r].end);
    if (walk.empty()) continue;
    const auto ray = static_cast<std::uint32_t>(begin + r);
    VoxelKey key = walk.key();
    z_lo = std::min(z_lo, key.z);
    z_hi = std::max(z_hi, key.z);
    const auto cell_of = [&](const VoxelKey& k) {
      return tiles.index(k) * kCells + TileGrid::cell(k);
    };
    std::uint32_t cell = cell_of(key);
    cuts.push_back({cell, {ray, {}}});
    std::uint64_t voxels = 1;
    while (walk.next()) {
      ++voxels;
      if (walk.last_axis() == 2) continue;
      const std::uint32_t c = cell_of(walk.key());
      if (c != cell) {
        cell = c;
        cuts.push_back({c, {ray, walk.steps()}});
      }
    }
    // Keys change monotonically along a ray: its z extent is its first and last voxel's.
    key = walk.key();
    z_lo = std::min(z_lo, key.z);
    z_hi = std::max(z_hi, key.z);
    out.incidences += voxels;
  }
  // Grouped by tile and cell, stably (a counting sort).
  const std::size_t cells = tiles.size() * kCells;
  out.first.assign(cells + 1, 0);
  for (const Cut& c : cuts) ++out.first[c.cell + 1];
  for (std::size_t t = 0; t < cells; ++t) out.first[t + 1] += out.first[t];
  std::vector<std::uint32_t> next(out.first.begin(), out.first.end() - 1);
  out.pieces.resize(cuts.size());
  for (const Cut& c : cuts) out.pieces[next[c.cell]++] = c.piece;
  if (z_lo <= z_hi) {
    out.layer_lo = brick_layer(z_lo);
    out.layer_hi = brick_layer(z_hi);
  }
}

// One tile's voxels, dense: bricks by (layer, y, x) within the tile, 512 voxels each. An
// unknown voxel holds NaN (no rule's value is NaN), so that an update reads and writes one
// cache line; which voxels this run touched is kept only for a tile of an existing map.
class TileBuffer {
 public:
  void reset(TileId id, std::int64_t layer_lo, std::int64_t layer_hi, bool continued) {
    x0_ = tile_first_key(id.x);
    y0_ = tile_first_key(id.y);
    layer_lo_ = layer_lo;
    z0_ = brick_layer_key(layer_lo);
    if (layer_hi - layer_lo >= kMaxLayers)
      fail("voxel: --order tiles: the rays span {} voxels of height; it takes at most {}",
           (layer_hi - layer_lo + 1) * BrickMap::kBrickSide, kMaxLayers * BrickMap::kBrickSide);
    layers_ = static_cast<int>(layer_hi - layer_lo + 1);
    const std::size_t bricks = brick_count();
    values_.resize(bricks * BrickMap::kBrickVoxels);
    std::fill(values_.begin(), values_.end(), kUnknown);
    continued_ = continued;
    touched_.assign(continued ? bricks * BrickMap::kMaskWords : 0, 0);
  }
  std::size_t bytes() const {
    return values_.size() * sizeof(float) + touched_.size() * sizeof(std::uint64_t);
  }

  // The bricks of the existing map's tile (the map being continued).
  void load(const BrickMap& tile) {
    tile.for_each_dense([&](BrickMap::BrickKey key, std::uint32_t b) {
      load_brick(key, tile.brick_values(b), tile.known_mask(b));
    });
    std::vector<float> same(BrickMap::kBrickVoxels);
    BrickMap::Mask all;
    all.fill(~std::uint64_t{0});
    tile.for_each_uniform([&](BrickMap::BrickKey key, const BrickMap::Uniform& u) {
      std::fill(same.begin(), same.end(), u.value);
      load_brick(key, same, all);
    });
  }

  // The piece's voxels in this tile: OctoMap's update with clamping, in the order they come.
  // The walk runs first, prefetching each voxel's value, and the updates follow: a tile is tens
  // of megabytes, so nearly every voxel is a cache miss, and this way many are in flight at
  // once instead of one per step of the walk.
  // The walk stops where it leaves `cell` (its x / y voxel offsets in the tile); `slots` is the
  // calling thread's room. Cells share no voxel, so threads may apply pieces of different cells
  // at once.
  void apply(OctomapRayWalk& walk, std::uint32_t cell, float update, float clamp_min,
             float clamp_max, float initial, ColumnEvidence* evidence, bool los,
             std::vector<std::uint32_t>& slots) {
    slots.clear();
    const std::uint32_t cx = (cell % kCellsPerSide) * kCellSide,
                        cy = (cell / kCellsPerSide) * kCellSide;
    std::uint32_t previous_column = ~0u;
    for (;;) {
      const VoxelKey k = walk.key();
      const auto lx = static_cast<std::uint32_t>(k.x - x0_);
      const auto ly = static_cast<std::uint32_t>(k.y - y0_);
      if (lx - cx >= static_cast<std::uint32_t>(kCellSide) ||
          ly - cy >= static_cast<std::uint32_t>(kCellSide))
        break;
      const auto lz = static_cast<std::uint32_t>(k.z - z0_);
      const std::uint32_t slot =
          ((((lz >> 3) * kTileBricks + (ly >> 3)) * kTileBricks + (lx >> 3)) << 9) | (lx & 7u) |
          ((ly & 7u) << 3) | ((lz & 7u) << 6);
      __builtin_prefetch(values_.data() + slot, 1);
      slots.push_back(slot);
      if (evidence != nullptr) {
        const std::uint32_t column = ly * kSide + lx;
        if (column != previous_column) {
          previous_column = column;
          evidence->count(k, los);
        }
      }
      if (!walk.next()) break;
    }
    float* values = values_.data();
    for (const std::uint32_t slot : slots) {
      const float v = values[slot];
      values[slot] = umbra_octomap_add(std::isnan(v) ? initial : v, update, clamp_min, clamp_max);
    }
    if (continued_)
      for (const std::uint32_t slot : slots) touched_[slot >> 6] |= std::uint64_t{1} << (slot & 63);
  }

  // The tile's known bricks into `into` (which then collapses its uniform ones); returns the
  // voxels this run touched. One pass over the buffer: `into`'s room is reserved for every
  // brick of the tile (address space; pages only as bricks fill them).
  std::uint64_t emit(BrickMap& into) const {
    const std::size_t bricks = brick_count();
    into.reserve_capacity(bricks);
    std::uint64_t touched = 0;
    for (std::size_t b = 0; b < bricks; ++b) {
      const float* v = values_.data() + b * BrickMap::kBrickVoxels;
      BrickMap::Mask known;
      bool any = false;
      for (std::size_t w = 0; w < BrickMap::kMaskWords; ++w) {
        std::uint64_t bits = 0;
        for (int i = 0; i < 64; ++i)
          bits |= static_cast<std::uint64_t>(!std::isnan(v[w * 64 + static_cast<std::size_t>(i)]))
                  << i;
        known[w] = bits;
        any |= bits != 0;
      }
      if (!any) continue;
      BrickMap::Mask touch = known;  // a new tile: every known voxel is this run's
      if (continued_)
        for (std::size_t w = 0; w < BrickMap::kMaskWords; ++w)
          touch[w] = touched_[b * BrickMap::kMaskWords + w];
      for (const std::uint64_t w : touch) touched += static_cast<std::uint64_t>(std::popcount(w));
      const auto bx = static_cast<AxisKey>(b % kTileBricks);
      const auto by = static_cast<AxisKey>((b / kTileBricks) % kTileBricks);
      const auto layer = static_cast<std::int64_t>(b / kLayerBricks);
      const VoxelKey origin{x0_ + bx * BrickMap::kBrickSide, y0_ + by * BrickMap::kBrickSide,
                            brick_layer_key(layer_lo_ + layer)};
      into.insert_dense(BrickMap::brick_key(origin),
                        std::span<const float>(v, BrickMap::kBrickVoxels), known, touch);
    }
    into.collapse_uniform();
    return touched;
  }

 private:
  void load_brick(BrickMap::BrickKey key, std::span<const float> values,
                  const BrickMap::Mask& known) {
    const std::size_t b = brick_of(BrickMap::brick_origin(key));
    float* out = values_.data() + b * BrickMap::kBrickVoxels;
    for (int i = 0; i < BrickMap::kBrickVoxels; ++i)
      if ((known[static_cast<std::size_t>(i >> 6)] >> (i & 63)) & 1u)
        out[i] = values[static_cast<std::size_t>(i)];
  }

  static constexpr float kUnknown = std::numeric_limits<float>::quiet_NaN();
  // Slots are 32-bit: 2^32 / (1024 bricks a layer x 512 voxels).
  static constexpr std::int64_t kMaxLayers = std::int64_t{1} << 13;
  std::size_t brick_count() const {
    return std::size_t{kLayerBricks} * static_cast<std::size_t>(layers_);
  }
  std::size_t brick_of(const VoxelKey& origin) const {
    const std::size_t bx = static_cast<std::size_t>(origin.x - x0_) >> 3;
    const std::size_t by = static_cast<std::size_t>(origin.y - y0_) >> 3;
    const std::size_t bz = static_cast<std::size_t>(origin.z - z0_) >> 3;
    return (bz * kTileBricks + by) * kTileBricks + bx;
  }

  AxisKey x0_ = 0, y0_ = 0, z0_ = 0;
  std::int64_t layer_lo_ = 0;
  int layers_ = 0;
  bool continued_ = false;
  std::vector<float> values_;
  std::vector<std::uint64_t> touched_;
};

// A tile to build: its id, its index in the rays' grid (SIZE_MAX: outside it, a tile only the
// existing map holds) and its pieces.
struct TileJob {
  TileId id;
  std::size_t index;
  std::uint64_t pieces;
};

// The tiles the rays reach and those of the existing map, in (y, x) order.
std::vector<TileJob> tiles_to_build(const TileGrid& tiles, std::span<const std::uint64_t> pieces,
                                    const TileStore& store) {
  std::vector<TileJob> jobs;
  for (std::size_t i = 0; i < tiles.size(); ++i)
    if (pieces[i] > 0) jobs.push_back({tiles.id(i), i, pieces[i]});
  for (const std::uint64_t packed : store.tiles_on_disk()) {
    const TileId id = TileId::unpack(packed);
    const bool inside = id.x >= tiles.x0 && id.x - tiles.x0 < tiles.nx && id.y >= tiles.y0 &&
                        id.y - tiles.y0 < tiles.ny;
    const std::size_t index =
        inside ? std::size_t{id.y - tiles.y0} * tiles.nx + (id.x - tiles.x0) : SIZE_MAX;
    if (index == SIZE_MAX || pieces[index] == 0) jobs.push_back({id, index, 0});
  }
  std::sort(jobs.begin(), jobs.end(),
            [](const TileJob& a, const TileJob& b) { return a.id.packed() < b.id.packed(); });
  return jobs;
}

// How many tiles to build at once: one per worker, fewer under a budget. A tile in the making
// holds its buffer and, as it is written, about as much again in bricks.
std::size_t tiles_at_once(std::int64_t layers, std::size_t memory_budget) {
  const std::size_t tile_bytes = std::size_t{kLayerBricks} *
                                 static_cast<std::size_t>(std::max<std::int64_t>(1, layers)) *
                                 BrickMap::kDenseBrickBytes * 2;
  const std::size_t workers = kernels::host_worker_count();
  if (memory_budget == 0) return workers;
  if (tile_bytes > memory_budget)
    log::warn("voxel: a tile of this map takes about {:.0f} MiB to build, over --memory {:.0f} MiB",
              tile_bytes / 1048576.0, memory_budget / 1048576.0);
  return std::clamp<std::size_t>(memory_budget / tile_bytes, 1, workers);
}

// What every tile's build reads.
struct SweepInputs {
  const VoxelMap& map;
  std::span<const VoxelRay> rays;
  const std::vector<Chunk>& chunks;
  OctomapGrid grid;
  const UpdateSettings& settings;
  ColumnEvidence* evidence;
  std::filesystem::path dir;
  std::int64_t layer_lo, layer_hi;  // the rays' brick layers
};

// A thread's room, reused tile after tile: the buffer, the tile's bricks and its file.
struct TileScratch {
  TileBuffer buffer;
  BrickMap bricks;
  std::string file;
};

// Totals over the tiles built concurrently.
struct SweepCounters {
  std::atomic<std::size_t> in_flight{0}, peak{0};  // buffer bytes
  std::atomic<std::uint64_t> touched{0}, map_bytes{0};
};

// Builds tile `job` — the existing map's tile, then its pieces in ray order — and writes its
// file; nothing for a tile with no ray and no bricks.
std::optional<MapTileEntry> build_tile(const SweepInputs& in, const TileJob& job,
                                       TileScratch& scratch, SweepCounters& counters) {
  // The existing tile first (its bricks may reach other heights than the rays).
  BrickMap existing;
  const bool continued = in.map.store->read_tile_copy(job.id, existing);
  std::int64_t lo = in.layer_lo, hi = in.layer_hi;
  const auto reach = [&](BrickMap::BrickKey key) {
    const std::int64_t layer = brick_layer(BrickMap::brick_origin(key).z);
    lo = std::min(lo, layer);
    hi = std::max(hi, layer);
  };
  existing.for_each_dense([&](BrickMap::BrickKey key, std::uint32_t) { reach(key); });
  existing.for_each_uniform([&](BrickMap::BrickKey key, const BrickMap::Uniform&) { reach(key); });
  if (lo > hi) return std::nullopt;

  TileBuffer& buffer = scratch.buffer;
  buffer.reset(job.id, lo, hi, continued);
  const std::size_t bytes = buffer.bytes();
  const std::size_t now = counters.in_flight.fetch_add(bytes) + bytes;
  for (std::size_t p = counters.peak.load();
       now > p && !counters.peak.compare_exchange_weak(p, now);) {
  }
  if (continued) {
    buffer.load(existing);
    existing = BrickMap();
  }
  const float initial = in.settings.initial_log_odds();
  const float clamp_min = in.settings.octomap.clamp_min, clamp_max = in.settings.octomap.clamp_max;
  if (job.index != SIZE_MAX) {
    // The tile's cells in parallel, each cell's pieces in ray order: every voxel meets its rays
    // in the order a serial loop gives them.
    // Isolated: a thread waiting for this tile's cells must not start another tile's build on
    // its own scratch (the caller's) meanwhile.
    tbb::enumerable_thread_specific<std::vector<std::uint32_t>> slots;
    tbb::this_task_arena::isolate([&] {
      tbb::parallel_for(std::uint32_t{0}, kCells, [&](std::uint32_t cell) {
        const std::size_t at = job.index * kCells + cell;
        std::vector<std::uint32_t>& room = slots.local();
        for (const Chunk& c : in.chunks)
          for (std::uint32_t k = c.first[at]; k < c.first[at + 1]; ++k) {
            const Piece& piece = c.pieces[k];
            const VoxelRay& ray = in.rays[piece.ray];
            OctomapRayWalk walk(in.grid, ray.origin, ray.end);
            walk.skip(piece.steps);
            buffer.apply(walk, cell, octomap_ray_update(ray, in.settings), clamp_min, clamp_max,
                         initial, in.evidence, ray.log_ratio >= 0.0f, room);
          }
      });
    });
  }
  BrickMap& bricks = scratch.bricks;
  bricks.clear();
  counters.touched.fetch_add(buffer.emit(bricks));
  counters.in_flight.fetch_sub(bytes);
  counters.map_bytes.fetch_add(TileStore::resident_bytes(bricks));
  const auto members = group_by_tile(bricks);
  const auto it = members.find(job.id.packed());
  if (it == members.end()) return std::nullopt;
  return write_voxel_map_tile(bricks, job.id, it->second, in.dir, scratch.file);
}

}  // namespace

TileSweepStats sweep_tiles(const VoxelMap& map, std::span<const VoxelRay> rays,
                           const UpdateSettings& settings, ColumnEvidence* evidence,
                           const std::filesystem::path& dir, std::vector<MapTileEntry>& entries,
                           std::size_t memory_budget) {
  if (settings.rule != UpdateRule::octomap)
    fail("voxel: --order tiles applies the octomap rule only (noisy-or needs whole rays)");
  if (rays.size() >= std::size_t{UINT32_MAX})
    fail("voxel: --order tiles takes at most {} rays a run", UINT32_MAX - 1);
  TileSweepStats stats;
  stats.update.rays = rays.size();
  stats.update.passes = 1;
  const OctomapGrid grid = map.grid();
  const TileGrid tiles(grid, rays);

  // Every ray cut into its tiles' pieces.
  auto t = Clock::now();
  const std::size_t chunk_count = (rays.size() + kChunkRays - 1) / kChunkRays;
  std::vector<Chunk> chunks(chunk_count);
  {
    Progress progress("voxel: cutting rays into tiles", rays.size());
    tbb::parallel_for(std::size_t{0}, chunk_count, [&](std::size_t c) {
      const std::size_t begin = c * kChunkRays, end = std::min(rays.size(), begin + kChunkRays);
      cut_chunk(grid, tiles, rays.subspan(begin, end - begin), begin, chunks[c]);
      progress.advance(end - begin);
    });
    progress.finish();
  }
  std::int64_t layer_lo = INT64_MAX, layer_hi = INT64_MIN;
  std::vector<std::uint64_t> tile_pieces(tiles.size(), 0);
  for (const Chunk& c : chunks) {
    layer_lo = std::min(layer_lo, c.layer_lo);
    layer_hi = std::max(layer_hi, c.layer_hi);
    stats.update.voxel_updates += c.incidences;
    stats.pieces += c.pieces.size();
    stats.piece_bytes += c.pieces.capacity() * sizeof(Piece) + c.first.capacity() * 4;
    for (std::size_t i = 0; i < tiles.size(); ++i)
      tile_pieces[i] += c.first[(i + 1) * kCells] - c.first[i * kCells];
  }
  stats.update.traverse_seconds = seconds_since(t);

  const std::vector<TileJob> jobs = tiles_to_build(tiles, tile_pieces, *map.store);
  stats.tiles = jobs.size();

  t = Clock::now();
  const SweepInputs in{map, rays, chunks, grid, settings, evidence, dir, layer_lo, layer_hi};
  tbb::enumerable_thread_specific<TileScratch> scratch;
  SweepCounters counters;
  std::mutex entries_lock;
  Progress progress("voxel: building tiles", stats.pieces);
  // At most `at_once` tiles in the making (the budget), every worker on their cells.
  const std::size_t at_once = tiles_at_once(layer_hi - layer_lo + 1, memory_budget);
  for (std::size_t group = 0; group < jobs.size(); group += at_once)
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(group, std::min(jobs.size(), group + at_once), 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t j = range.begin(); j != range.end(); ++j) {
            if (const auto entry = build_tile(in, jobs[j], scratch.local(), counters)) {
              const std::lock_guard<std::mutex> hold(entries_lock);
              entries.push_back(*entry);
            }
            progress.advance(jobs[j].pieces);
          }
        },
        tbb::simple_partitioner());
  progress.finish();
  stats.update.kernel_seconds = seconds_since(t);
  stats.update.voxels_touched = counters.touched.load();
  stats.map_bytes = counters.map_bytes.load();
  stats.peak_tile_bytes = counters.peak.load();
  return stats;
}

}  // namespace umbra::voxel
