#pragma once
// The raster cells whose centres lie inside a footprint: the ground under a building (a DTM's
// median there) and, for evaluations, its roof (a DSM's 90th percentile, the paper-style truth).
#include <cstdint>
#include <vector>

#include "raster/footprint_geometry.hpp"
#include "raster/raster.hpp"

namespace umbra::raster {

// The finite values of the cells of `r` whose centre is inside `polygon` (same CRS).
std::vector<double> cells_inside(const Raster<float>& r, const PlanPolygon& polygon);

// Per cell of `grid` (row-major): 1 where its centre is inside one of `polygons`, else 0.
std::vector<std::uint8_t> inside_mask(const Georef& grid, const std::vector<PlanPolygon>& polygons);

// The p-th percentile (0..100, linear between the sorted values, numpy's default); NaN when
// empty.
double percentile(std::vector<double> values, double p);

}  // namespace umbra::raster
