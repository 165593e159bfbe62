#pragma once
// Max-height mip pyramid: level L holds the maximum over 2^L x 2^L blocks of level 0 (the DSM),
// nodata counting as -infinity. The top level is a single cell.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/grid_view.hpp"

namespace umbra::kernels {

class MaxPyramid {
 public:
  explicit MaxPyramid(GridView<const float> heights);

  int top_level() const { return static_cast<int>(levels_.size()); }  // levels 1..top stored
  // Upper bound of every height in cells rows [row0, row1] x cols [col0, col1]: the max of the
  // level-L blocks covering them (2 x 2 of them for a box at most 2^L cells on each side).
  float box_max(int level, std::int64_t row0, std::int64_t row1, std::int64_t col0,
                std::int64_t col1) const {
    const Level& l = levels_[level - 1];
    const std::int64_t bc0 = col0 >> level, bc1 = col1 >> level;
    float m = -std::numeric_limits<float>::infinity();
    for (std::int64_t br = row0 >> level; br <= (row1 >> level); ++br) {
      const float* line = &l.max[br * l.width];
      for (std::int64_t bc = bc0; bc <= bc1; ++bc) m = std::max(m, line[bc]);
    }
    return m;
  }
  float global_max() const { return global_max_; }
  // Level L (1..top_level()) as a row-major grid, for backends that upload it.
  std::int64_t level_width(int level) const { return levels_[level - 1].width; }
  std::int64_t level_height(int level) const { return levels_[level - 1].height; }
  const std::vector<float>& level_max(int level) const { return levels_[level - 1].max; }

 private:
  struct Level {
    std::int64_t width = 0;
    std::int64_t height = 0;
    std::vector<float> max;
  };
  std::vector<Level> levels_;
  float global_max_;
};

}  // namespace umbra::kernels
