#include "raster/footprint_cells.hpp"

#include <algorithm>
#include <cmath>

namespace umbra::raster {

std::vector<double> cells_inside(const Raster<float>& r, const PlanPolygon& poly) {
  std::vector<double> out;
  const GeoTransform& t = r.georef.transform;
  const CellIndex a = t.cell_at(poly.xmin, poly.ymax), b = t.cell_at(poly.xmax, poly.ymin);
  for (std::int64_t row = std::max<std::int64_t>(0, a.row);
       row <= std::min<std::int64_t>(r.height() - 1, b.row); ++row)
    for (std::int64_t col = std::max<std::int64_t>(0, a.col);
         col <= std::min<std::int64_t>(r.width() - 1, b.col); ++col) {
      const double x = t.col_centre_x(col), y = t.row_centre_y(row);
      if (!contains(poly, x, y)) continue;
      const float v = r.at(row, col);
      if (std::isfinite(v) && !(r.nodata && v == *r.nodata)) out.push_back(v);
    }
  return out;
}

std::vector<std::uint8_t> inside_mask(const Georef& grid,
                                      const std::vector<PlanPolygon>& polygons) {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(grid.width * grid.height), 0);
  const GeoTransform& t = grid.transform;
  for (const PlanPolygon& poly : polygons) {
    const CellIndex a = t.cell_at(poly.xmin, poly.ymax), b = t.cell_at(poly.xmax, poly.ymin);
    for (std::int64_t row = std::max<std::int64_t>(0, a.row);
         row <= std::min<std::int64_t>(grid.height - 1, b.row); ++row)
      for (std::int64_t col = std::max<std::int64_t>(0, a.col);
           col <= std::min<std::int64_t>(grid.width - 1, b.col); ++col)
        if (contains(poly, t.col_centre_x(col), t.row_centre_y(row)))
          mask[static_cast<std::size_t>(row * grid.width + col)] = 1;
  }
  return mask;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace umbra::raster
