#pragma once
// Tile plans for bulk SEM beyond one process (`umbra sem --plan`, `umbra mosaic`): the DSM cut
// into tiles on the bulk tile grid, each computed alone (its own GeoTIFFs and a marker when
// complete) by any engine — GNU parallel, a Slurm job array, xargs -P — and mosaicked into a VRT
// or one COG with the values of a one-process run.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "raster/gdal_io.hpp"
#include "raster/raster.hpp"
#include "raster/tile_window.hpp"

namespace umbra::raster {

inline constexpr const char* kSemPlanFormat = "umbra-sem-plan";
inline constexpr int kSemPlanVersion = 2;

struct SemPlan {
  std::filesystem::path dsm;  // absolute
  std::string dsm_checksum;   // FNV-1a 64 over the tile checksums: one value for the DSM, hex
  // Per tile, FNV-1a 64 of the DSM's values in it as umbra reads them (float32, nodata as NaN):
  // a tile run checks only the tiles its window reads, and a VRT DSM is checked by its values.
  std::vector<std::string> dsm_tile_checksums;
  std::int64_t dsm_width = 0, dsm_height = 0;
  std::int64_t plan_tile = 0;  // cells, a multiple of the bulk tile
  std::int64_t halo_cells = 0;
  bool whole_dsm_halo = false;
  double memory_estimate_bytes = 0;   // one tile's working memory
  nlohmann::json bulk;                // the bulk run's settings and products (cmd_sem's keys)
  std::vector<std::string> products;  // "cube", "svf", "vsf", "mean_mask", "open_sky", "visible"
  std::vector<GridRegion> tiles;      // row-major
};

struct DsmChecksums {
  std::vector<std::string> tiles;  // per tile, 16 hex digits
  std::string whole;               // over the tile checksums
  std::int64_t valid_cells = 0;    // not nodata
};
// The values of every tile of `tiles`, read in strips (bounded memory at any tile size).
DsmChecksums dsm_checksums(const RasterSource& dsm, const std::vector<GridRegion>& tiles);
// The tiles holding a cell that tile k's run reads: its cells and the halo around them.
std::vector<std::size_t> tiles_read_by(const SemPlan& plan, std::size_t k);
// Throws naming the DSM, the plan and the first of `tiles` whose values changed.
void verify_dsm_tiles(const SemPlan& plan, const std::filesystem::path& plan_path,
                      const RasterSource& dsm, const std::vector<std::size_t>& tiles);
// The same for the tiles that tile k's run reads.
void verify_dsm_for_tile(const SemPlan& plan, const std::filesystem::path& plan_path,
                         const RasterSource& dsm, std::size_t k);

// Tiles of `plan_tile` cells (rounded up to a multiple of `bulk_tile`) over a width x height grid.
std::vector<GridRegion> plan_tiles(std::int64_t width, std::int64_t height, std::int64_t plan_tile,
                                   std::int64_t bulk_tile);
// The smallest multiple of `bulk_tile` that cuts the grid into at most `count` tiles.
std::int64_t plan_tile_for_count(std::int64_t width, std::int64_t height, std::int64_t count,
                                 std::int64_t bulk_tile);

void write_sem_plan(const std::filesystem::path& path, const SemPlan& plan);
// Throws naming the file for another format or version, or a damaged plan.
SemPlan read_sem_plan(const std::filesystem::path& path);
// The checksum of the plan itself (its settings, DSM and tiles): a tile computed under another
// plan is not reused.
std::string plan_checksum(const SemPlan& plan);

// Where a tile's product goes in `dir`: tile_K.tif for the cube, tile_K.svf.tif, ...
std::filesystem::path tile_product_path(const std::filesystem::path& dir, std::size_t tile,
                                        const std::string& product);
std::filesystem::path tile_marker_path(const std::filesystem::path& dir, std::size_t tile);
// True when the tile's marker names this plan and every product is there.
bool tile_complete(const SemPlan& plan, const std::filesystem::path& dir, std::size_t tile);
void mark_tile_complete(const SemPlan& plan, const std::filesystem::path& dir, std::size_t tile);
// The folder a plan's tiles go to unless told: PLAN_STEM.tiles beside the plan.
std::filesystem::path default_tiles_dir(const std::filesystem::path& plan_path);

// Every tile's `product` as one raster: a VRT (output .vrt), or a COG (.tif) through a VRT; the
// first tile's metadata and band descriptions are kept. Throws naming the first missing or
// incomplete tile.
void mosaic_product(const SemPlan& plan, const std::filesystem::path& dir,
                    const std::string& product, const std::filesystem::path& output,
                    Compression compression);

}  // namespace umbra::raster
