#include "voxel/ranks.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "voxel/voxel_map.hpp"

namespace umbra::voxel {
namespace {

constexpr double kTileVoxels = TileSharding::kTileVoxels;

std::int64_t floor_to_int(double v) { return static_cast<std::int64_t>(std::floor(v)); }

}  // namespace

TileSharding::TileSharding(const VoxelMap& map, int ranks, int rank)
    : resolution_(map.volume.resolution), ranks_(ranks), rank_(rank) {
  if (ranks < 1 || rank < 0 || rank >= ranks) fail("rank {} of {} ranks", rank, ranks);
  const TileId lo = tile_of_key(map.min_key()), hi = tile_of_key(map.max_key());
  first_x_ = lo.x;
  first_y_ = lo.y;
  tiles_x_ = std::int64_t{hi.x} - lo.x + 1;
  tiles_y_ = std::int64_t{hi.y} - lo.y + 1;
}

int TileSharding::owner(TileId t) const {
  const std::int64_t index =
      (std::int64_t{t.y} - first_y_) * tiles_x_ + (std::int64_t{t.x} - first_x_);
  return static_cast<int>(((index % ranks_) + ranks_) % ranks_);
}

void TileSharding::ranks_of(const VoxelRay& ray, std::vector<int>& out) const {
  out.clear();
  // Tile coordinates (a tile is one unit) of the path's ends; the margin of one voxel covers
  // OctoMap's float keys at the tiles' edges.
  const auto u = [&](float x) { return tile_coordinate(x, resolution_); };
  const double ax = u(ray.origin[0]), ay = u(ray.origin[1]);
  const double bx = u(ray.end[0]), by = u(ray.end[1]);
  const double m = 1.0 / kTileVoxels;
  const double x_lo = std::min(ax, bx), x_hi = std::max(ax, bx);
  for (std::int64_t tx = floor_to_int(x_lo - m); tx <= floor_to_int(x_hi + m); ++tx) {
    // The path's y range over this column of tiles (widened by the margin).
    double y0 = ay, y1 = by;
    if (bx != ax) {
      const double c0 = std::clamp(static_cast<double>(tx) - m, x_lo, x_hi);
      const double c1 = std::clamp(static_cast<double>(tx) + 1.0 + m, x_lo, x_hi);
      y0 = ay + (by - ay) * (c0 - ax) / (bx - ax);
      y1 = ay + (by - ay) * (c1 - ax) / (bx - ax);
    }
    for (std::int64_t ty = floor_to_int(std::min(y0, y1) - m);
         ty <= floor_to_int(std::max(y0, y1) + m); ++ty)
      out.push_back(owner({static_cast<std::uint32_t>(tx), static_cast<std::uint32_t>(ty)}));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

std::vector<TileId> TileSharding::tiles_of_rank(int rank) const {
  std::vector<TileId> tiles;
  for (std::int64_t y = 0; y < tiles_y_; ++y)
    for (std::int64_t x = 0; x < tiles_x_; ++x) {
      const TileId t{static_cast<std::uint32_t>(first_x_ + x),
                     static_cast<std::uint32_t>(first_y_ + y)};
      if (owner(t) == rank) tiles.push_back(t);
    }
  return tiles;
}

std::pair<std::size_t, std::size_t> share_of(std::size_t rows, const RankGroup& group) {
  const auto r = static_cast<std::size_t>(group.rank()), n = static_cast<std::size_t>(group.size());
  return {rows * r / n, rows * (r + 1) / n};
}

HeldRays route_rays(std::span<const VoxelRay> rays, const TileSharding& tiles, RankGroup& group) {
  const auto ranks = static_cast<std::size_t>(group.size());
  // Every rank's count: this rank's rays come after those of the ranks before it.
  std::vector<std::uint64_t> counts(ranks, 0);
  counts[static_cast<std::size_t>(group.rank())] = rays.size();
  group.sum(counts);
  HeldRays held;
  std::uint64_t first = 0;
  for (std::size_t k = 0; k < ranks; ++k) {
    if (k < static_cast<std::size_t>(group.rank())) first += counts[k];
    held.total += counts[k];
  }
  constexpr std::size_t kRecord = sizeof(std::uint64_t) + sizeof(VoxelRay);
  static_assert(std::is_trivially_copyable_v<VoxelRay>);
  std::vector<std::string> parts(ranks);
  std::vector<int> to;
  char record[kRecord];
  for (std::size_t i = 0; i < rays.size(); ++i) {
    tiles.ranks_of(rays[i], to);
    const std::uint64_t index = first + i;
    std::memcpy(record, &index, sizeof index);
    std::memcpy(record + sizeof index, &rays[i], sizeof(VoxelRay));
    for (const int k : to) parts[static_cast<std::size_t>(k)].append(record, kRecord);
    held.copies_sent += to.size();
  }
  // Each rank's rays arrive in its order and the ranks' shares follow one another: in rank
  // order they are the run's order.
  const std::vector<std::string> received = group.exchange(parts);
  std::size_t count = 0;
  for (const std::string& part : received) count += part.size() / kRecord;
  held.rays.resize(count);
  held.index.resize(count);
  std::size_t j = 0;
  for (const std::string& part : received) {
    if (part.size() % kRecord != 0)
      fail("voxel: a rank sent {} bytes of rays, not whole rays", part.size());
    for (std::size_t o = 0; o < part.size(); o += kRecord, ++j) {
      std::memcpy(&held.index[j], part.data() + o, sizeof(std::uint64_t));
      std::memcpy(&held.rays[j], part.data() + o + sizeof(std::uint64_t), sizeof(VoxelRay));
    }
  }
  return held;
}

}  // namespace umbra::voxel
