#pragma once
// The posterior entropy of every voxel of the box, as a GeoTIFF with one band per voxel layer
// (band 1 the lowest; its description the layer's bottom and top heights in the CRS): pixel =
// voxel column, value = H(p) = -p log2 p - (1 - p) log2 (1 - p) bits of the voxel's
// P(occupied), NaN where the voxel is unknown. 1 bit is "no idea", 0 is certain; the prior of
// the noisy-or rule (P 0.01) is 0.08 bits, so an unknown voxel is not the same as an uncertain
// one. Opens in QGIS as a band per height.
#include <filesystem>

#include "voxel/voxel_map.hpp"

namespace umbra::voxel {

// The entropy in bits of a voxel with this log-odds.
double voxel_entropy_bits(float log_odds);

// Refuses (naming the flag and file) a box of more than 5e8 voxels or 65535 layers.
void check_entropy_raster(const VoxelMap& map, const std::filesystem::path& path);
void write_entropy_raster(const VoxelMap& map, const std::filesystem::path& path);

}  // namespace umbra::voxel
