#pragma once
// The map as a height raster of LOD1 columns: per voxel column of the box, the height h that
// best explains its voxels as solid below h and free above — the h maximising the summed
// evidence (log-odds minus the prior's) of the voxels below it — with an uncertainty band (every
// h whose sum is within 1 of the best, a likelihood ratio of e) and the evidence (rays through
// the column: all, LOS, blocked). A column no ray crossed is nodata; one with no evidence of
// anything solid has the box's floor.
#include <filesystem>
#include <vector>

#include "raster/raster.hpp"
#include "voxel/accumulate.hpp"

namespace umbra::voxel {

struct HeightRaster {
  raster::Georef georef;                 // north-up, one pixel per voxel column
  std::vector<float> height, low, high;  // row-major (row 0 north); NaN: no evidence
  std::vector<std::uint32_t> rays, los, blocked;
};

// `prior_log_odds`: the value of a voxel before any ray (UpdateSettings::initial_log_odds).
HeightRaster height_raster(const VoxelMap& map, const ColumnEvidence& evidence,
                           float prior_log_odds);

// Six float32 bands: height_m, height_low_m, height_high_m, rays, los, blocked.
void write_height_raster(const HeightRaster& heights, const std::filesystem::path& path);

// The height band as a colour PNG with a legend (raster/png_render), `low` .. `high` metres,
// nodata transparent: the same rendering as `umbra convert DSM.tif DSM.png`.
void write_height_png(const HeightRaster& heights, double low, double high,
                      const std::filesystem::path& path);

// A vertical section of the map along x at `northing` (CRS metres): P(occupied) per voxel,
// unknown voxels transparent, z up.
void write_slice_png(const VoxelMap& map, double northing, const std::filesystem::path& path);

}  // namespace umbra::voxel
