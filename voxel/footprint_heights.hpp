#pragma once
// Per-footprint LOD1 heights from a voxel height raster: over the raster's columns whose centre
// lies inside the footprint and that some ray crossed, the median of the column heights and of
// the band's edges, and the rays through those columns.
#include <span>
#include <vector>

#include "raster/footprint_geometry.hpp"
#include "raster/footprints.hpp"
#include "voxel/height_raster.hpp"

namespace umbra::voxel {

struct FootprintHeight {
  double height_m = NAN, height_low_m = NAN, height_high_m = NAN;  // NaN: no evidence
  std::uint64_t rays = 0;
  std::uint64_t columns = 0;  // columns with evidence inside the footprint
};

std::vector<FootprintHeight> footprint_heights(const HeightRaster& heights,
                                               const raster::FootprintSet& footprints);
std::vector<FootprintHeight> footprint_heights(const HeightRaster& heights,
                                               std::span<const raster::PlanPolygon> footprints);

// The field names of annotate_footprints, in FootprintHeight's order.
inline const std::vector<std::string> kFootprintHeightFields = {"height_m", "height_low_m",
                                                                "height_high_m", "rays"};

}  // namespace umbra::voxel
