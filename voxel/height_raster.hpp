#pragma once
// The map as a height raster: per voxel column of the box, the top of the highest occupied
// voxel (P >= 0.5), an uncertainty band (the top of the highest voxel with P >= 0.7, and with
// P >= 0.3) and the evidence (rays through the column: all, LOS, blocked). A column no ray
// crossed is nodata; one whose voxels are all free has the box's floor.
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

HeightRaster height_raster(const VoxelMap& map, const ColumnEvidence& evidence);

// Six float32 bands: height_m, height_low_m, height_high_m, rays, los, blocked.
void write_height_raster(const HeightRaster& heights, const std::filesystem::path& path);

// An 8-bit colour rendering of the height band (PNG), nodata transparent, heights from `low`
// (dark) to `high` (bright).
void write_height_png(const HeightRaster& heights, double low, double high,
                      const std::filesystem::path& path);

}  // namespace umbra::voxel
