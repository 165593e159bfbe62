#pragma once
// The steps of `umbra voxel` that only a run split over ranks has (voxel/ranks.hpp): agreeing
// on an unreadable input, forgetting the other ranks' tiles of a continued map, gathering the
// map and the counts on rank 0, and every rank writing its own tiles of a .uvx map.
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/ranks.hpp"
#include "voxel/voxel_job.hpp"
#include "voxel/voxel_map_dir.hpp"

namespace umbra::voxel {

// An input some rank could not read, agreed on by every rank: said once by rank 0, and every
// rank leaves normally (no rank waits in a collective for it).
class AgreedInputError : public Error {
 public:
  using Error::Error;
};

// Collective: returns when no rank has an `error` (empty: none); else throws AgreedInputError
// on every rank, rank 0's naming the first rank that failed.
void agree_on_error(RankGroup& group, const std::string& error);

// Forgets the bricks of the other ranks' tiles (of a continued map read whole).
void drop_other_ranks_tiles(BrickMap& bricks, const TileSharding& tiles);

// Collective: every rank's part of the map to rank 0, whose `map` becomes the whole map (with
// `gather_tiles`); the evidence and the counts of `s` summed over the ranks, on every rank
// (`own_peak_rss`: this rank's, the largest is kept).
void merge_ranks(VoxelMap& map, ColumnEvidence* evidence, const TileSharding& tiles,
                 RankGroup& group, VoxelSummary& s, bool gather_tiles, std::uint64_t own_peak_rss);

// Collective: every rank writes its own tiles of the .uvx map at `dir`, rank 0 the manifest
// naming them all (its summary; the other ranks get an empty one).
MapDirSummary write_rank_tiles(const VoxelMap& map, const std::filesystem::path& dir,
                               const TileSharding& tiles, RankGroup& group);

// "x_y, x_y, ... and N more" for messages.
std::string tile_names(const std::vector<TileId>& tiles);

}  // namespace umbra::voxel
