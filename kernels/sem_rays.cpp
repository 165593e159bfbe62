#include "kernels/sem_rays.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/angles.hpp"
#include "kernels/sem_common.h"

namespace umbra::kernels {

void azimuth_east_north(double azimuth_deg, double& east, double& north) {
  const double quadrant = std::floor(azimuth_deg / 90.0);
  const double local = deg_to_rad(azimuth_deg - 90.0 * quadrant);
  const double e0 = std::sin(local);
  const double n0 = std::cos(local);
  switch (static_cast<int>(quadrant) & 3) {
    case 0:
      east = e0;
      north = n0;
      break;
    case 1:
      east = n0;
      north = -e0;
      break;
    case 2:
      east = -e0;
      north = -n0;
      break;
    default:
      east = -n0;
      north = e0;
      break;
  }
}

RayTable::RayTable(const SemSettings& settings, const HeightGrid& grid)
    : grid_width_(grid.heights.width), grid_height_(grid.heights.height) {
  const int count = settings.azimuth_count();
  stride_ = static_cast<std::size_t>(std::max(grid_width_, grid_height_)) + 1;
  directions_.resize(count);
  lengths_.resize(count);
  d_row_.resize(stride_ * count);
  d_col_.resize(stride_ * count);
  offset_.resize(stride_ * count);
  inverse_distance_.resize(stride_ * count);

  for (int a = 0; a < count; ++a) {
    double east = 0, north = 0;
    azimuth_east_north(settings.azimuth_deg(a), east, north);
    // Grid axes: columns grow east, rows grow south; per-cell steps scaled by the cell size.
    const double step_col = east / grid.cell_width_m;
    const double step_row = -north / grid.cell_height_m;
    RayDirection dir;
    dir.major_is_col = std::fabs(step_col) >= std::fabs(step_row);
    const double major = dir.major_is_col ? step_col : step_row;
    const double minor = dir.major_is_col ? step_row : step_col;
    dir.major_sign = major >= 0 ? 1 : -1;
    const double slope = minor / std::fabs(major);
    dir.minor_slope = std::fabs(slope);
    const std::int64_t extent = dir.major_is_col ? grid_width_ : grid_height_;

    int length = 0;
    for (std::int64_t k = 1; k <= extent; ++k) {
      const auto major_off = static_cast<std::int32_t>(dir.major_sign * k);
      const auto minor_off =
          static_cast<std::int32_t>(umbra_round_half_away(static_cast<double>(k) * slope));
      const std::int32_t dc = dir.major_is_col ? major_off : minor_off;
      const std::int32_t dr = dir.major_is_col ? minor_off : major_off;
      const double dx = dc * grid.cell_width_m, dy = dr * grid.cell_height_m;
      if (std::sqrt(dx * dx + dy * dy) > settings.max_distance_m) break;
      const float inv = umbra_inverse_distance(dc, dr, grid.cell_width_m, grid.cell_height_m);
      const std::size_t i = start(a) + static_cast<std::size_t>(k);
      d_row_[i] = dr;
      d_col_[i] = dc;
      offset_[i] = dr * grid.heights.row_stride + dc;
      inverse_distance_[i] = inv;
      length = static_cast<int>(k);
    }
    if (length > 0) {
      const std::int32_t last_minor =
          dir.major_is_col ? d_row_[start(a) + length] : d_col_[start(a) + length];
      dir.minor_sign = last_minor > 0 ? 1 : (last_minor < 0 ? -1 : 0);
    }
    directions_[a] = dir;
    lengths_[a] = length;
  }
}

int RayTable::first_minor_outside(int azimuth, std::int64_t minor_pos, int limit) const {
  const RayDirection& dir = directions_[azimuth];
  if (dir.minor_sign == 0 || limit <= 1) return limit;
  // The ray leaves through the minor side at the first k with |minor offset| >= threshold.
  // |offset(k)| = round(k * slope), so k is about (threshold - 0.5) / slope: estimate it, then
  // settle it on the table itself (the estimate can be off by one in floating point).
  const std::int32_t* minor = dir.major_is_col ? d_row(azimuth) : d_col(azimuth);
  const std::int64_t minor_extent = dir.major_is_col ? grid_height_ : grid_width_;
  const std::int64_t threshold = dir.minor_sign > 0 ? minor_extent - minor_pos : minor_pos + 1;
  auto reached = [&](int k) { return std::abs(static_cast<std::int64_t>(minor[k])) >= threshold; };
  const double estimate = std::ceil((static_cast<double>(threshold) - 0.5) / dir.minor_slope);
  int k = estimate >= limit ? limit - 1 : std::max(1, static_cast<int>(estimate));
  while (k > 1 && reached(k - 1)) --k;
  while (k < limit && !reached(k)) ++k;
  return k;
}

int RayTable::longest() const {
  int most = 0;
  for (int length : lengths_) most = std::max(most, length);
  return most;
}

int RayTable::first_outside(int azimuth, CellIndex target) const {
  const RayDirection& dir = directions_[azimuth];
  // Along the major axis the checkpoint index equals the offset.
  const std::int64_t major_pos = dir.major_is_col ? target.col : target.row;
  const std::int64_t major_extent = dir.major_is_col ? grid_width_ : grid_height_;
  const std::int64_t major_steps = dir.major_sign > 0 ? major_extent - major_pos : major_pos + 1;
  const int limit = static_cast<int>(std::min<std::int64_t>(major_steps, lengths_[azimuth] + 1));
  return first_minor_outside(azimuth, dir.major_is_col ? target.row : target.col, limit);
}

void RayTable::first_outside_row(int azimuth, CellIndex first, int lanes, int* end) const {
  const RayDirection& dir = directions_[azimuth];
  if (!dir.major_is_col) {
    for (int j = 0; j < lanes; ++j) end[j] = first_outside(azimuth, {first.row, first.col + j});
    return;
  }
  // Columns are the major axis: each lane has its own column limit, the row test is shared.
  const int length_limit = lengths_[azimuth] + 1;
  int widest = 0;
  for (int j = 0; j < lanes; ++j) {
    const std::int64_t col = first.col + j;
    const std::int64_t steps = dir.major_sign > 0 ? grid_width_ - col : col + 1;
    end[j] = static_cast<int>(std::min<std::int64_t>(steps, length_limit));
    widest = std::max(widest, end[j]);
  }
  const int minor_end = first_minor_outside(azimuth, first.row, widest);
  for (int j = 0; j < lanes; ++j) end[j] = std::min(end[j], minor_end);
}

}  // namespace umbra::kernels
