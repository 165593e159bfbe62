#include "mapping/joint_clutter.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "raster/footprint_cells.hpp"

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
  const double x0 = g.transform.origin_x, y1 = g.transform.origin_y;
  tbb::parallel_for(std::size_t{0}, obs.size(), [&](std::size_t i) {
    const double t_el = obs.tan_el[i];
    if (!(t_el > 0) || !std::isfinite(t_el)) return;
    const double az = obs.grid_az_deg[i] * std::numbers::pi / 180.0;
    const double dx = std::sin(az), dy = std::cos(az);
    const double px = obs.x[obs.receiver[i]], py = obs.y[obs.receiver[i]];
    const double z0 = obs.receiver_z(i);
    auto col = static_cast<std::int64_t>(std::floor((px - x0) / cell));
    auto row = static_cast<std::int64_t>(std::floor((y1 - py) / cell));
    const double step_x = std::abs(dx) > 1e-12 ? cell / std::abs(dx) : INFINITY;
    const double step_y = std::abs(dy) > 1e-12 ? cell / std::abs(dy) : INFINITY;
    double next_x = std::abs(dx) > 1e-12
                        ? (x0 + static_cast<double>(col + (dx > 0)) * cell - px) / dx
                        : INFINITY;
    double next_y = std::abs(dy) > 1e-12
                        ? (y1 - static_cast<double>(row + (dy < 0)) * cell - py) / dy
                        : INFINITY;
    // The path's lowest point in a column is where it enters it (it rises as it goes).
    double t = 0;
    while (z0 + t * t_el <= top) {
      if (col >= 0 && row >= 0 && col < g.width && row < g.height) {
        const auto k = static_cast<std::size_t>(row * g.width + col);
        if (!own.data[k] && heights.height[k] > z0 + t * t_el) {
          under[i] = 1;
          return;
        }
      } else if ((col < 0 && dx <= 0) || (col >= g.width && dx >= 0) || (row < 0 && dy >= 0) ||
                 (row >= g.height && dy <= 0)) {
        return;  // outside the raster and moving away from it
      }
      if (next_x < next_y) {
        t = next_x, next_x += step_x, col += dx > 0 ? 1 : -1;
      } else {
        t = next_y, next_y += step_y, row += dy > 0 ? -1 : 1;
      }
    }
  });
  return under;
}

}  // namespace umbra::mapping
