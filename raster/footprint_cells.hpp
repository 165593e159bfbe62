#pragma once
// The raster cells whose centres lie inside a footprint: the ground under a building (a DTM's
// median there) and, for evaluations, its roof (a DSM's 90th percentile, the paper-style truth).
#include <vector>

#include "raster/footprint_geometry.hpp"
#include "raster/raster.hpp"

namespace umbra::mapping {

// The finite values of the cells of `r` whose centre is inside `polygon` (same CRS).
std::vector<double> cells_inside(const raster::Raster<float>& r,
                                 const raster::PlanPolygon& polygon);

// The p-th percentile (0..100, nearest rank on the sorted values); NaN when empty.
double percentile(std::vector<double> values, double p);

}  // namespace umbra::mapping
