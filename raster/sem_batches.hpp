#pragma once
// Bulk SEM as an iteration: the target cells of a mask, tile by tile (each tile's DSM window
// holds every cell its rays can reach), in batches of the kernel's preferred size, handed to a
// consumer with their masks. The GeoTIFF writer of `umbra sem --all` is one consumer; shadow
// matching's candidate grids and voxel seeding are others.
#include <cstdint>
#include <optional>
#include <span>

#include "kernels/backend.hpp"
#include "raster/gdal_io.hpp"
#include "raster/target_mask.hpp"
#include "raster/tile_window.hpp"

namespace umbra::raster {

struct SemBatch {
  const TileWindow& tile;
  std::span<const CellIndex> cells;  // target cells of the batch, tile coordinates
  std::span<const float> elevation;  // their masks, cell-major: cells.size() x azimuths
};

class SemBatchConsumer {
 public:
  virtual ~SemBatchConsumer() = default;
  // `targets`: the tile's target cells on valid DSM heights (its batches hold them all).
  virtual void begin_tile(const TileWindow& /*tile*/, std::size_t /*targets*/) {}
  virtual void batch(const SemBatch& batch) = 0;
  virtual void end_tile(const TileWindow& /*tile*/) {}
};

struct SemIteration {
  std::uint64_t targets = 0;         // cells computed
  std::uint64_t nodata_targets = 0;  // target cells on DSM nodata (never handed out)
  std::uint64_t cell_azimuths = 0;
  std::uint64_t tiles = 0;
  double kernel_seconds = 0;
};

// Validated settings (clamp_max_distance first); tile_size in cells. Shows a progress bar.
// With `region`, only its cells: tiles from its corner (a corner on the tile grid reads the same
// windows, so gives the same masks, as the whole grid's run).
SemIteration for_each_sem_batch(const RasterSource& dsm, const TargetMask& targets,
                                const kernels::SemSettings& settings, std::int64_t tile_size,
                                kernels::Backend& backend, SemBatchConsumer& consumer,
                                std::optional<GridRegion> region = std::nullopt);

}  // namespace umbra::raster
