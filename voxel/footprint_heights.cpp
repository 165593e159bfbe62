#include "voxel/footprint_heights.hpp"

#include <algorithm>
#include <cmath>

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
  const raster::GeoTransform& t = h.georef.transform;
  for (const raster::PlanPolygon& polygon : polygons) {
    FootprintHeight fh;
    std::vector<float> height, low, high;
    const auto col0 = std::max<std::int64_t>(
        0, static_cast<std::int64_t>(std::floor((polygon.xmin - t.origin_x) / t.cell_width_m)));
    const auto col1 = std::min<std::int64_t>(
        h.georef.width - 1,
        static_cast<std::int64_t>(std::floor((polygon.xmax - t.origin_x) / t.cell_width_m)));
    const auto row0 = std::max<std::int64_t>(
        0, static_cast<std::int64_t>(std::floor((t.origin_y - polygon.ymax) / t.cell_height_m)));
    const auto row1 = std::min<std::int64_t>(
        h.georef.height - 1,
        static_cast<std::int64_t>(std::floor((t.origin_y - polygon.ymin) / t.cell_height_m)));
    for (std::int64_t row = row0; row <= row1; ++row)
      for (std::int64_t col = col0; col <= col1; ++col) {
        if (!raster::contains(polygon, t.col_centre_x(col), t.row_centre_y(row))) continue;
        const auto i = static_cast<std::size_t>(row * h.georef.width + col);
        if (h.rays[i] == 0) continue;
        fh.rays += h.rays[i];
        ++fh.columns;
        height.push_back(h.height[i]);
        low.push_back(h.low[i]);
        high.push_back(h.high[i]);
      }
    fh.height_m = median(height);
    fh.height_low_m = median(low);
    fh.height_high_m = median(high);
    out.push_back(fh);
  }
  return out;
}

}  // namespace umbra::voxel
