#pragma once
// The checkpoints of every azimuth's ray, as offsets from the target cell. They depend only on
// the azimuth, the cell size, the max distance and the grid's row stride, so they are computed
// once per grid and shared by all targets.
#include <cstdint>
#include <vector>

#include "kernels/sem_settings.hpp"

namespace umbra::kernels {

struct RayDirection {
  bool major_is_col = true;  // one checkpoint per column (else per row)
  int major_sign = 1;        // +1: towards larger column/row index
  int minor_sign = 0;        // direction the minor offset moves in (0: it never moves)
  double minor_slope = 0.0;  // |minor offset| per checkpoint before rounding
};

class RayTable {
 public:
  RayTable(const SemSettings& settings, const HeightGrid& grid);

  int azimuth_count() const { return static_cast<int>(directions_.size()); }
  const RayDirection& direction(int azimuth) const { return directions_[azimuth]; }
  // Checkpoints k = 1..length(azimuth) (index 0 is the target itself, unused).
  int length(int azimuth) const { return lengths_[azimuth]; }
  // The most checkpoints of any azimuth.
  int longest() const;
  const std::int32_t* d_row(int azimuth) const { return &d_row_[start(azimuth)]; }
  const std::int32_t* d_col(int azimuth) const { return &d_col_[start(azimuth)]; }
  const std::int64_t* offset(int azimuth) const { return &offset_[start(azimuth)]; }
  const float* inverse_distance(int azimuth) const { return &inverse_distance_[start(azimuth)]; }

  // First checkpoint index k >= 1 of the ray from `target` that falls outside the grid, or
  // length + 1 if every checkpoint within the max distance is inside. The DSM edge was reached
  // before the max distance exactly when the result is <= length.
  int first_outside(int azimuth, CellIndex target) const;
  // The same for `lanes` targets side by side in one row starting at `first`, into end[]; the
  // shared axis is searched once.
  void first_outside_row(int azimuth, CellIndex first, int lanes, int* end) const;

 private:
  int first_minor_outside(int azimuth, std::int64_t minor_pos, int limit) const;
  std::size_t start(int azimuth) const { return static_cast<std::size_t>(azimuth) * stride_; }

  std::int64_t grid_width_;
  std::int64_t grid_height_;
  std::size_t stride_;  // entries reserved per azimuth
  std::vector<RayDirection> directions_;
  std::vector<int> lengths_;
  std::vector<std::int32_t> d_row_;
  std::vector<std::int32_t> d_col_;
  std::vector<std::int64_t> offset_;
  std::vector<float> inverse_distance_;
};

// Unit direction of an azimuth in grid axes (east, north), reduced by quadrant so that
// azimuth + 90° is an exact 90° rotation of azimuth.
void azimuth_east_north(double azimuth_deg, double& east, double& north);

}  // namespace umbra::kernels
