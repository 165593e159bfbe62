#pragma once
// The cells of a north-up grid that a horizontal ray crosses, in order (a 2D DDA,
// Amanatides-Woo): from the point at distance t0 along the ray (x, y) + t (dx, dy), (dx, dy) a
// unit vector, each cell with the distance at which the ray enters it (t0 for the first).
#include <cmath>
#include <cstdint>

#include "raster/raster.hpp"

namespace umbra::raster {

// Calls visit(row, col, t) for every cell from the start on, cells outside the grid included
// (their rows and columns out of range), until visit returns false.
template <class Visit>
void walk_grid_cells(const GeoTransform& g, double x, double y, double dx, double dy, double t0,
                     Visit&& visit) {
  const double w = g.cell_width_m, h = g.cell_height_m;
  const double px = x + (t0 + 1e-6) * dx, py = y + (t0 + 1e-6) * dy;
  auto col = static_cast<std::int64_t>(std::floor((px - g.origin_x) / w));
  auto row = static_cast<std::int64_t>(std::floor((g.origin_y - py) / h));
  const bool along_x = std::abs(dx) > 1e-12, along_y = std::abs(dy) > 1e-12;
  const double step_x = along_x ? w / std::abs(dx) : INFINITY;
  const double step_y = along_y ? h / std::abs(dy) : INFINITY;
  double next_x =
      along_x ? (g.origin_x + static_cast<double>(col + (dx > 0)) * w - x) / dx : INFINITY;
  double next_y =
      along_y ? (g.origin_y - static_cast<double>(row + (dy < 0)) * h - y) / dy : INFINITY;
  double t = t0;
  while (visit(row, col, t)) {
    if (next_x < next_y) {
      t = next_x, next_x += step_x, col += dx > 0 ? 1 : -1;
    } else {
      t = next_y, next_y += step_y, row += dy > 0 ? -1 : 1;
    }
  }
}

}  // namespace umbra::raster
