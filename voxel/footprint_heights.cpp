#include "voxel/footprint_heights.hpp"

#include <algorithm>
#include <cmath>

#include "raster/footprint_cells.hpp"
#include "raster/footprint_geometry.hpp"

namespace umbra::voxel {
namespace {

double median(std::vector<float>& v) {
  if (v.empty()) return NAN;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (v.size() % 2) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

}  // namespace

std::vector<FootprintHeight> footprint_heights(const HeightRaster& h,
                                               const raster::FootprintSet& footprints) {
  std::vector<raster::PlanPolygon> polygons;
  polygons.reserve(footprints.footprints.size());
  for (const raster::Footprint& f : footprints.footprints)
    polygons.push_back(raster::make_plan_polygon(f.rings));
  return footprint_heights(h, polygons);
}

std::vector<FootprintHeight> footprint_heights(const HeightRaster& h,
                                               std::span<const raster::PlanPolygon> polygons) {
  std::vector<FootprintHeight> out;
  for (const raster::PlanPolygon& polygon : polygons) {
    FootprintHeight fh;
    std::vector<float> height, low, high;
    raster::for_each_cell_inside(h.georef, polygon, [&](std::size_t i) {
      if (h.rays[i] == 0) return;
      fh.rays += h.rays[i];
      ++fh.columns;
      height.push_back(h.height[i]);
      low.push_back(h.low[i]);
      high.push_back(h.high[i]);
    });
    fh.height_m = median(height);
    fh.height_low_m = median(low);
    fh.height_high_m = median(high);
    out.push_back(fh);
  }
  return out;
}

}  // namespace umbra::voxel
