#include "voxel/tile_groups.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "voxel/brick_map.hpp"
#include "voxel/ranks.hpp"

namespace umbra::voxel {
namespace {

constexpr double kVoxelsPerTileSide = TileSharding::kTileVoxels;

}  // namespace

TileGroups::TileGroups(const VoxelMap& map,
                       const std::unordered_map<std::uint64_t, std::size_t>& tile_bytes,
                       std::span<const VoxelRay> rays, bool may_add_bricks, std::size_t room,
                       const std::function<bool(TileId)>& held)
    : resolution_(map.volume.resolution) {
  // The box's tiles and any others the rays reach (rays need not be clipped to the box).
  const VoxelKey lo = map.min_key(), hi = map.max_key();
  const TileId first = TileSharding::tile_of_key(lo), last = TileSharding::tile_of_key(hi);
  std::int64_t x0 = first.x, y0 = first.y, x1 = last.x, y1 = last.y;
  const double m = 1.0 / kVoxelsPerTileSide;
  for (const VoxelRay& ray : rays)
    for (const auto& p : {ray.origin, ray.end}) {
      const double u = TileSharding::tile_coordinate(p[0], resolution_),
                   v = TileSharding::tile_coordinate(p[1], resolution_);
      x0 = std::min(x0, static_cast<std::int64_t>(std::floor(u - m)));
      x1 = std::max(x1, static_cast<std::int64_t>(std::floor(u + m)));
      y0 = std::min(y0, static_cast<std::int64_t>(std::floor(v - m)));
      y1 = std::max(y1, static_cast<std::int64_t>(std::floor(v + m)));
    }
  first_x_ = x0;
  first_y_ = y0;
  tiles_x_ = x1 - x0 + 1;
  tiles_y_ = y1 - y0 + 1;
  if (double(tiles_x_) * double(tiles_y_) > double(1 << 24))
    fail("voxel: the rays reach {} x {} tiles of {} voxels; clip them to the map's box", tiles_x_,
         tiles_y_, TileSharding::kTileVoxels);
  const auto tiles = static_cast<std::size_t>(tiles_x_ * tiles_y_);
  std::vector<double> bytes(tiles, 0.0);
  for (const auto& [packed, b] : tile_bytes) {
    const std::int64_t i = index(TileId::unpack(packed));
    if (i >= 0) bytes[static_cast<std::size_t>(i)] += static_cast<double>(b);
  }
  std::vector<double> added(tiles, 0.0), working(tiles, 0.0);
  for (const VoxelRay& ray : rays) {
    const double voxels = ray_voxel_bound(ray, resolution_);
    const double brick_bytes = may_add_bricks ? (voxels / BrickMap::kBrickSide + 1) *
                                                    static_cast<double>(BrickMap::kDenseBrickBytes)
                                              : 0.0;
    const double working_bytes = voxels * static_cast<double>(kWorkingBytes);
    const double ax = TileSharding::tile_coordinate(ray.origin[0], resolution_);
    const double ay = TileSharding::tile_coordinate(ray.origin[1], resolution_);
    const double bx = TileSharding::tile_coordinate(ray.end[0], resolution_);
    const double by = TileSharding::tile_coordinate(ray.end[1], resolution_);
    // Points a quarter of a tile apart along the x/y path, each its share of the bricks.
    const int n = static_cast<int>(std::ceil(4.0 * std::hypot(bx - ax, by - ay))) + 1;
    for (int k = 0; k < n; ++k) {
      const double t = (k + 0.5) / n;
      const TileId at{static_cast<std::uint32_t>(std::floor(ax + (bx - ax) * t)),
                      static_cast<std::uint32_t>(std::floor(ay + (by - ay) * t))};
      const std::int64_t i = index(at);
      if (i < 0 || (held && !held(at))) continue;
      added[static_cast<std::size_t>(i)] += brick_bytes / n;
      working[static_cast<std::size_t>(i)] += working_bytes / n;
    }
  }
  const double layers = std::floor(double(hi.z) / BrickMap::kBrickSide) -
                        std::floor(double(lo.z) / BrickMap::kBrickSide) + 1;
  const double whole =
      double(kTileBricks) * kTileBricks * layers * static_cast<double>(BrickMap::kDenseBrickBytes);
  for (std::size_t i = 0; i < tiles; ++i)
    bytes[i] = std::min(whole, bytes[i] + added[i]) + working[i];
  // Greedy runs in row order: a tile joins the group while the group stays within the room.
  first_.push_back(0);
  double sum = 0;
  for (std::size_t i = 0; i < tiles; ++i) {
    if (i > static_cast<std::size_t>(first_.back()) && sum + bytes[i] > static_cast<double>(room)) {
      first_.push_back(static_cast<std::int64_t>(i));
      bytes_.push_back(static_cast<std::size_t>(sum));
      sum = 0;
    }
    sum += bytes[i];
  }
  first_.push_back(static_cast<std::int64_t>(tiles));
  bytes_.push_back(static_cast<std::size_t>(sum));
}

}  // namespace umbra::voxel
