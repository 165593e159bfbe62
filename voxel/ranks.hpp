#pragma once
// A voxel map split over processes (ranks) by x/y tile: the 256 x 256-voxel columns of
// voxel/tile_file.hpp, dealt round-robin in row order over the map's box. A rank keeps only the
// voxels of its tiles; each ray goes to every rank whose tiles its x/y path crosses and is
// traversed there in full, the voxels of other ranks' tiles dropped. The OctoMap rule is then
// exact per voxel (each voxel sees its rays in the run's order); the noisy-OR rule completes
// each ray's fixed-point softplus sum over the ranks once per batch (an integer sum, so the same
// bits as one process). RankGroup is the few collective operations this needs; the Open MPI
// one is in mpi/, nothing here depends on MPI.
#include <bit>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "voxel/octomap_ray.hpp"
#include "voxel/rays.hpp"
#include "voxel/tile_file.hpp"

namespace umbra::voxel {

// An error of one rank inside a split run (the others may be waiting for it in a collective:
// the job must be aborted). Errors every rank agrees on are plain umbra::Error.
class RankFailure : public Error {
 public:
  using Error::Error;
};

class RankGroup {
 public:
  virtual ~RankGroup() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // The element-wise sum over every rank, in place on each.
  virtual void sum(std::span<std::uint64_t> values) = 0;
  // parts[k] goes to rank k (parts has size() entries); returns what each rank sent to this
  // one, by rank.
  virtual std::vector<std::string> exchange(const std::vector<std::string>& parts) = 0;
  // Rank 0 gets every rank's bytes, by rank; the others get nothing.
  virtual std::vector<std::string> gather(const std::string& bytes) = 0;
  // Bytes this rank has sent to the others so far (its share of the communication volume).
  virtual std::uint64_t bytes_sent() const = 0;
};

struct VoxelMap;

class TileSharding {
 public:
  static constexpr std::uint32_t kTileVoxels = kTileBricks * BrickMap::kBrickSide;  // per side

  // The tiles of `map`'s box over `ranks` ranks, seen from rank `rank`.
  TileSharding(const VoxelMap& map, int ranks, int rank);

  int ranks() const { return ranks_; }
  int rank() const { return rank_; }
  static TileId tile_of_key(const VoxelKey& k) {
    // tile_of(BrickMap::brick_key(k)) without its range check (it runs per voxel).
    constexpr std::int64_t kBias = BrickMap::kAxisBias;
    constexpr int kShift = std::countr_zero(kTileVoxels);
    return {static_cast<std::uint32_t>((std::int64_t{k.x} + kBias) >> kShift),
            static_cast<std::uint32_t>((std::int64_t{k.y} + kBias) >> kShift)};
  }
  // A map-frame coordinate in tiles (tile t spans [t, t + 1) along its axis), where a key is
  // floor(x / resolution) + 32768, biased as the bricks' keys are.
  static double tile_coordinate(float x, double resolution) {
    const double offset =
        static_cast<double>(kOctomapKeyOffset) + static_cast<double>(BrickMap::kAxisBias);
    return (static_cast<double>(x) / resolution + offset) / kTileVoxels;
  }
  int owner(TileId t) const;
  bool owns(TileId t) const { return owner(t) == rank_; }
  bool owns(const VoxelKey& k) const { return owns(tile_of_key(k)); }

  // The ranks whose tiles the ray's x/y path passes within a voxel of (a superset of those
  // whose voxels OctoMap's traversal meets), ascending, into `out`.
  void ranks_of(const VoxelRay& ray, std::vector<int>& out) const;

  // This rank's tiles in the box, as "x_y" names (for messages and the summary).
  std::vector<TileId> tiles_of_rank(int rank) const;

 private:
  double resolution_;
  std::int64_t first_x_ = 0, first_y_ = 0;  // the box's first tile
  std::int64_t tiles_x_ = 1, tiles_y_ = 1;
  int ranks_ = 1, rank_ = 0;
};

// The rays of this rank's share of a table (the contiguous block of `rows` this rank reads):
// [begin, end) of the rows.
std::pair<std::size_t, std::size_t> share_of(std::size_t rows, const RankGroup& group);

// Sends each of `rays` (this rank's share, in table order) to every rank whose tiles it
// crosses; returns the rays this rank holds, in the run's order, with their indices in it
// (`first_index`: the index of this rank's first ray among all ranks').
struct HeldRays {
  std::vector<VoxelRay> rays;
  std::vector<std::uint64_t> index;
  std::uint64_t total = 0;        // rays over every rank's share
  std::uint64_t copies_sent = 0;  // ray copies this rank sent (to itself included)
};
HeldRays route_rays(std::span<const VoxelRay> rays, const TileSharding& tiles, RankGroup& group);

}  // namespace umbra::voxel
