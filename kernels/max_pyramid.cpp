#include "kernels/max_pyramid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace umbra::kernels {

MaxPyramid::MaxPyramid(GridView<const float> heights) {
  constexpr float kLowest = -std::numeric_limits<float>::infinity();
  std::int64_t width = heights.width;
  std::int64_t height = heights.height;
  auto source = [&](std::int64_t r, std::int64_t c) {
    const float h = heights(r, c);
    return std::isnan(h) ? kLowest : h;
  };
  while (width > 1 || height > 1) {
    Level next;
    next.width = (width + 1) / 2;
    next.height = (height + 1) / 2;
    next.max.assign(static_cast<std::size_t>(next.width * next.height), kLowest);
    for (std::int64_t r = 0; r < height; ++r) {
      for (std::int64_t c = 0; c < width; ++c) {
        const float h = levels_.empty() ? source(r, c) : levels_.back().max[r * width + c];
        float& m = next.max[(r / 2) * next.width + c / 2];
        m = std::max(m, h);
      }
    }
    width = next.width;
    height = next.height;
    levels_.push_back(std::move(next));
  }
  global_max_ = levels_.empty() ? (heights.cell_count() == 1 ? source(0, 0) : kLowest)
                                : levels_.back().max[0];
}

}  // namespace umbra::kernels
