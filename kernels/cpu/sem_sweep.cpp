#include "kernels/cpu/sem_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/sem_common.h"
#include "kernels/sem_rays.hpp"

namespace umbra::kernels::cpu {
namespace {

struct LineGeometry {
  bool major_is_col;
  int sign;      // direction of travel along the major axis
  double slope;  // minor cells per major step in the direction of travel
  double east, north;
};

LineGeometry geometry(const HeightGrid& grid, double azimuth_deg) {
  LineGeometry g{};
  azimuth_east_north(azimuth_deg, g.east, g.north);
  const double step_col = g.east / grid.cell_width_m, step_row = -g.north / grid.cell_height_m;
  g.major_is_col = std::fabs(step_col) >= std::fabs(step_row);
  const double major = g.major_is_col ? step_col : step_row;
  const double minor = g.major_is_col ? step_row : step_col;
  g.sign = major >= 0 ? 1 : -1;
  g.slope = minor / std::fabs(major);
  return g;
}

// Minor offset of the line at major coordinate m, relative to the line's intercept.
std::int64_t line_offset(const LineGeometry& g, std::int64_t m) {
  return static_cast<std::int64_t>(
      umbra_round_half_away(static_cast<double>(m * g.sign) * g.slope));
}

double along(const HeightGrid& grid, const LineGeometry& g, std::int64_t row, std::int64_t col) {
  return (static_cast<double>(col) * grid.cell_width_m) * g.east -
         (static_cast<double>(row) * grid.cell_height_m) * g.north;
}

}  // namespace

double along_azimuth_m(const HeightGrid& grid, double azimuth_deg, CellIndex from, CellIndex to) {
  const LineGeometry g = geometry(grid, azimuth_deg);
  return along(grid, g, to.row, to.col) - along(grid, g, from.row, from.col);
}

std::vector<CellIndex> sweep_line_ahead(const HeightGrid& grid, double azimuth_deg,
                                        CellIndex target) {
  const LineGeometry g = geometry(grid, azimuth_deg);
  const std::int64_t major_extent = g.major_is_col ? grid.heights.width : grid.heights.height;
  const std::int64_t minor_extent = g.major_is_col ? grid.heights.height : grid.heights.width;
  const std::int64_t m0 = g.major_is_col ? target.col : target.row;
  const std::int64_t n0 = g.major_is_col ? target.row : target.col;
  const std::int64_t intercept = n0 - line_offset(g, m0);
  std::vector<CellIndex> cells;
  for (std::int64_t m = m0 + g.sign; m >= 0 && m < major_extent; m += g.sign) {
    const std::int64_t n = intercept + line_offset(g, m);
    if (n < 0 || n >= minor_extent) break;  // the line is monotone: once out, out for good
    cells.push_back(g.major_is_col ? CellIndex{n, m} : CellIndex{m, n});
  }
  return cells;
}

void sweep_azimuth(const HeightGrid& grid, double azimuth_deg, double observer_height_m,
                   std::int64_t row_begin, std::int64_t row_end, float* tangent_out) {
  const LineGeometry g = geometry(grid, azimuth_deg);
  const std::int64_t width = grid.heights.width, height = grid.heights.height;
  const std::int64_t major_extent = g.major_is_col ? width : height;
  const std::int64_t minor_extent = g.major_is_col ? height : width;
  // The line's minor offset depends on the major coordinate only: one table for all lines.
  std::vector<std::int64_t> offset_at(static_cast<std::size_t>(major_extent));
  for (std::int64_t m = 0; m < major_extent; ++m) offset_at[m] = line_offset(g, m);
  // Every cell lies on exactly one line: intercept = n - offset(m). Intercepts span the minor
  // extent widened by the largest offset.
  std::int64_t lo = std::numeric_limits<std::int64_t>::max(),
               hi = std::numeric_limits<std::int64_t>::min();
  for (std::int64_t m : {std::int64_t{0}, major_extent - 1}) {
    lo = std::min(lo, -offset_at[m]);
    hi = std::max(hi, minor_extent - 1 - offset_at[m]);
  }
  std::vector<double> hull_s, hull_h;  // upper hull of the cells passed, nearest last
  const std::int64_t far_end = g.sign > 0 ? major_extent - 1 : 0;
  // Walking back from the far end, n(m) is monotone: find where the line enters the grid by
  // binary search, walk until it leaves.
  auto offset_of_step = [&](std::int64_t step) { return offset_at[far_end - g.sign * step]; };
  const bool grows = offset_of_step(major_extent - 1) >= offset_of_step(0);  // walking back
  auto inside = [&](std::int64_t b, std::int64_t step) {
    const std::int64_t n = b + offset_of_step(step);
    return n >= 0 && n < minor_extent;
  };
  auto before_grid = [&](std::int64_t b, std::int64_t step) {  // not yet entered at this step
    const std::int64_t n = b + offset_of_step(step);
    return grows ? n < 0 : n >= minor_extent;
  };
  // Rows along a line are monotone in the walk: a walk that has passed the strip stops. With
  // columns as the major axis a line's rows are b + offsets, so lines wholly above or below the
  // strip are skipped.
  const auto [offset_min, offset_max] = std::minmax_element(offset_at.begin(), offset_at.end());
  const bool rows_grow = g.major_is_col ? grows : g.sign < 0;
  for (std::int64_t b = lo; b <= hi; ++b) {
    if (g.major_is_col && (b + *offset_max < row_begin || b + *offset_min >= row_end)) continue;
    hull_s.clear();
    hull_h.clear();
    std::int64_t first = 0, last = major_extent;  // first step inside
    while (first < last) {
      const std::int64_t mid = first + (last - first) / 2;
      if (before_grid(b, mid))
        first = mid + 1;
      else
        last = mid;
    }
    for (std::int64_t step = first; step < major_extent && inside(b, step); ++step) {
      const std::int64_t m = far_end - g.sign * step;
      const std::int64_t n = b + offset_at[m];
      const std::int64_t row = g.major_is_col ? n : m, col = g.major_is_col ? m : n;
      if (rows_grow ? row >= row_end : row < row_begin) break;
      const bool in_strip = row >= row_begin && row < row_end;
      const float h = grid.heights(row, col);
      float unused = 0.0f;
      float& out = in_strip ? tangent_out[(row - row_begin) * width + col] : unused;
      if (std::isnan(h)) {
        out = std::numeric_limits<float>::quiet_NaN();
        continue;  // nodata never blocks
      }
      const double s = along(grid, g, row, col);
      // Pop hull vertices that the new point hides (they lie under its tangent).
      auto slope = [&](std::size_t i, double z) { return (hull_h[i] - z) / (hull_s[i] - s); };
      while (hull_s.size() >= 2 && slope(hull_s.size() - 2, h) >= slope(hull_s.size() - 1, h)) {
        hull_s.pop_back();
        hull_h.pop_back();
      }
      out = -std::numeric_limits<float>::infinity();
      if (in_strip && !hull_s.empty()) {
        // A raised observer sees its tangent at or beyond the ground point's: walk outwards.
        const double z = static_cast<double>(h) + observer_height_m;
        std::size_t i = hull_s.size() - 1;
        double best = slope(i, z);
        while (i > 0 && slope(i - 1, z) >= best) best = slope(--i, z);
        out = static_cast<float>(best);
      }
      hull_s.push_back(s);
      hull_h.push_back(h);
    }
  }
}

}  // namespace umbra::kernels::cpu
