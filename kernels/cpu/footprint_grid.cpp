#include "kernels/cpu/footprint_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace umbra::kernels::cpu {
namespace {

// Widening of every box: paths and boxes are floats in a frame a few km across (rounding below
// 1e-3 m); 1 cm keeps every box the float test could accept in the cells the walk visits, a
// path through a cell corner included.
constexpr double kMargin = 0.01;

}  // namespace

FootprintGrid::FootprintGrid(const FootprintEdges& fp) {
  const std::size_t n = fp.footprints();
  if (n == 0) return;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (std::size_t i = 0; i < n; ++i) {
    x0 = std::min(x0, double(fp.boxes[4 * i]) - kMargin);
    y0 = std::min(y0, double(fp.boxes[4 * i + 1]) - kMargin);
    x1 = std::max(x1, double(fp.boxes[4 * i + 2]) + kMargin);
    y1 = std::max(y1, double(fp.boxes[4 * i + 3]) + kMargin);
  }
  // About one cell per footprint, at most 2048 a side.
  const double w = x1 - x0, h = y1 - y0;
  cell_ = std::max({std::sqrt(w * h / static_cast<double>(n)), w / 2048.0, h / 2048.0, 1e-3});
  x0_ = x0, y0_ = y0;
  nx_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(w / cell_)));
  ny_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(h / cell_)));
  const auto cell_range = [&](std::size_t i, std::int64_t& c0, std::int64_t& c1, std::int64_t& r0,
                              std::int64_t& r1) {
    const auto at = [&](double v, double origin, std::int64_t count) {
      return std::clamp(static_cast<std::int64_t>(std::floor((v - origin) / cell_)),
                        std::int64_t{0}, count - 1);
    };
    c0 = at(double(fp.boxes[4 * i]) - kMargin, x0_, nx_);
    r0 = at(double(fp.boxes[4 * i + 1]) - kMargin, y0_, ny_);
    c1 = at(double(fp.boxes[4 * i + 2]) + kMargin, x0_, nx_);
    r1 = at(double(fp.boxes[4 * i + 3]) + kMargin, y0_, ny_);
  };
  first_.assign(static_cast<std::size_t>(nx_ * ny_) + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {  // count, then fill (footprints ascending per cell)
    std::vector<std::uint32_t> fill(first_.begin(), first_.end() - 1);
    if (pass == 1) ids_.resize(first_.back());
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t c0, c1, r0, r1;
      cell_range(i, c0, c1, r0, r1);
      for (std::int64_t r = r0; r <= r1; ++r)
        for (std::int64_t c = c0; c <= c1; ++c) {
          const auto k = static_cast<std::size_t>(r * nx_ + c);
          if (pass == 0)
            ++first_[k + 1];
          else
            ids_[fill[k]++] = static_cast<std::uint32_t>(i);
        }
    }
    if (pass == 0)
      for (std::size_t k = 1; k < first_.size(); ++k) first_[k] += first_[k - 1];
  }
}

void FootprintGrid::candidates(float px, float py, float sx, float sy, float max_t,
                               std::vector<std::uint32_t>& out) const {
  out.clear();
  if (nx_ == 0 || !(max_t >= 0.0f)) return;
  const double x = px - x0_, y = py - y0_, dx = sx, dy = sy;
  const double w = static_cast<double>(nx_) * cell_, h = static_cast<double>(ny_) * cell_;
  // The segment's part inside the grid.
  double lo = 0.0, hi = max_t;
  const auto clip = [&](double p, double d, double extent) {
    if (d == 0.0) {
      if (p < 0.0 || p > extent) hi = -1.0;
      return;
    }
    double a = (0.0 - p) / d, b = (extent - p) / d;
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a), hi = std::min(hi, b);
  };
  clip(x, dx, w);
  clip(y, dy, h);
  if (lo > hi) return;
  const double ex = x + lo * dx, ey = y + lo * dy;
  std::int64_t c =
      std::clamp(static_cast<std::int64_t>(std::floor(ex / cell_)), std::int64_t{0}, nx_ - 1);
  std::int64_t r =
      std::clamp(static_cast<std::int64_t>(std::floor(ey / cell_)), std::int64_t{0}, ny_ - 1);
  const std::int64_t step_c = dx > 0 ? 1 : -1, step_r = dy > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double delta_c = dx != 0 ? cell_ / std::fabs(dx) : inf;
  const double delta_r = dy != 0 ? cell_ / std::fabs(dy) : inf;
  double next_c = dx != 0 ? ((static_cast<double>(c) + (dx > 0 ? 1 : 0)) * cell_ - x) / dx : inf;
  double next_r = dy != 0 ? ((static_cast<double>(r) + (dy > 0 ? 1 : 0)) * cell_ - y) / dy : inf;
  while (true) {
    const auto k = static_cast<std::size_t>(r * nx_ + c);
    out.insert(out.end(), ids_.begin() + first_[k], ids_.begin() + first_[k + 1]);
    const double t = std::min(next_c, next_r);
    if (t > hi) break;
    if (next_c <= next_r) {
      c += step_c, next_c += delta_c;
    } else {
      r += step_r, next_r += delta_r;
    }
    if (c < 0 || c >= nx_ || r < 0 || r >= ny_) break;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace umbra::kernels::cpu
