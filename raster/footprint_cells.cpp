#include "raster/footprint_cells.hpp"

#include <algorithm>
#include <cmath>

namespace umbra::raster {

std::vector<double> cells_inside(const Raster<float>& r, const PlanPolygon& poly) {
  std::vector<double> out;
  for_each_cell_inside(r.georef, poly, [&](std::size_t i) {
    const float v = r.data[i];
    if (std::isfinite(v) && !(r.nodata && v == *r.nodata)) out.push_back(v);
  });
  return out;
}

std::vector<std::uint8_t> inside_mask(const Georef& grid,
                                      const std::vector<PlanPolygon>& polygons) {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(grid.width * grid.height), 0);
  for (const PlanPolygon& poly : polygons)
    for_each_cell_inside(grid, poly, [&](std::size_t i) { mask[i] = 1; });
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
