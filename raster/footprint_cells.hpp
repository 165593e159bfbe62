#pragma once
// The raster cells whose centres lie inside a footprint: the ground under a building (a DTM's
// median there) and, for evaluations, its roof (a DSM's 90th percentile, the paper-style truth).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "raster/footprint_geometry.hpp"
#include "raster/raster.hpp"

namespace umbra::raster {

// f(index) (row-major) for every cell of `grid` whose centre is inside `polygon` (same CRS),
// row by row; only the cells of the polygon's box are tested.
template <class F>
void for_each_cell_inside(const Georef& grid, const PlanPolygon& polygon, F&& f) {
  const GeoTransform& t = grid.transform;
  const CellIndex a = t.cell_at(polygon.xmin, polygon.ymax);
  const CellIndex b = t.cell_at(polygon.xmax, polygon.ymin);
  for (std::int64_t row = std::max<std::int64_t>(0, a.row);
       row <= std::min<std::int64_t>(grid.height - 1, b.row); ++row)
    for (std::int64_t col = std::max<std::int64_t>(0, a.col);
         col <= std::min<std::int64_t>(grid.width - 1, b.col); ++col)
      if (contains(polygon, t.col_centre_x(col), t.row_centre_y(row)))
        f(static_cast<std::size_t>(row * grid.width + col));
}

// The finite values of the cells of `r` whose centre is inside `polygon` (same CRS).
std::vector<double> cells_inside(const Raster<float>& r, const PlanPolygon& polygon);

// Per cell of `grid` (row-major): 1 where its centre is inside one of `polygons`, else 0.
std::vector<std::uint8_t> inside_mask(const Georef& grid, const std::vector<PlanPolygon>& polygons);

// The p-th percentile (0..100, linear between the sorted values, numpy's default); NaN when
// empty.
double percentile(std::vector<double> values, double p);

}  // namespace umbra::raster
