#include "mapping/joint_clutter.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "raster/footprint_cells.hpp"
#include "raster/grid_walk.hpp"

namespace umbra::mapping {

std::vector<std::uint8_t> paths_under_clutter(const gnss::MapObservations& obs,
                                              const voxel::HeightRaster& heights,
                                              std::span<const raster::PlanPolygon> footprints,
                                              double margin_m) {
  const raster::Georef& g = heights.georef;
  const double cell = g.transform.cell_width_m;
  // The columns that belong to a footprint: inside one, or within the margin of one.
  cv::Mat own(static_cast<int>(g.height), static_cast<int>(g.width), CV_8U, cv::Scalar(0));
  for (const raster::PlanPolygon& p : footprints)
    raster::for_each_cell_inside(g, p, [&](std::size_t k) { own.data[k] = 1; });
  const int r = static_cast<int>(std::ceil(margin_m / cell));
  if (r > 0)
    cv::dilate(own, own,
               cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  float top = -INFINITY;
  for (std::size_t k = 0; k < heights.height.size(); ++k)
    if (!own.data[k] && std::isfinite(heights.height[k])) top = std::max(top, heights.height[k]);

  std::vector<std::uint8_t> under(obs.size(), 0);
  tbb::parallel_for(std::size_t{0}, obs.size(), [&](std::size_t i) {
    const double t_el = obs.tan_el[i];
    if (!(t_el > 0) || !std::isfinite(t_el)) return;
    const double az = obs.grid_az_deg[i] * std::numbers::pi / 180.0;
    const double dx = std::sin(az), dy = std::cos(az);
    const double z0 = obs.receiver_z(i);
    // The path's lowest point in a column is where it enters it (it rises as it goes).
    raster::walk_grid_cells(g.transform, obs.x[obs.receiver[i]], obs.y[obs.receiver[i]], dx, dy,
                            0.0, [&](std::int64_t row, std::int64_t col, double t) {
                              const double z = z0 + t * t_el;
                              if (z > top) return false;
                              if (col < 0 || row < 0 || col >= g.width || row >= g.height)
                                // Outside the raster: on, unless moving away from it.
                                return !((col < 0 && dx <= 0) || (col >= g.width && dx >= 0) ||
                                         (row < 0 && dy >= 0) || (row >= g.height && dy <= 0));
                              const auto k = static_cast<std::size_t>(row * g.width + col);
                              if (!own.data[k] && heights.height[k] > z) under[i] = 1;
                              return under[i] == 0;
                            });
  });
  return under;
}

}  // namespace umbra::mapping
