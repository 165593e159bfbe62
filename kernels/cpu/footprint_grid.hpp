#pragma once
// A uniform grid over footprint boxes for the CPU crossing kernel: a path tests the footprints
// listed in the cells it passes instead of every footprint's box (a city's 10^5 footprints
// against 10^6 paths). Each footprint is listed in every cell its box, widened by a margin far
// above float rounding, overlaps, and the cells are walked in double precision (Amanatides-Woo),
// so the candidates include every footprint the kernel's own float box test accepts; the kernel
// then runs the same tests in footprint order, so the result is the brute force's bit for bit.
#include <cstdint>
#include <vector>

#include "kernels/footprint_ray_kernel.hpp"

namespace umbra::kernels::cpu {

class FootprintGrid {
 public:
  explicit FootprintGrid(const FootprintEdges& footprints);
  // The footprints whose box the path p + t s, t in [0, max_t], may meet, ascending, into `out`.
  void candidates(float px, float py, float sx, float sy, float max_t,
                  std::vector<std::uint32_t>& out) const;
  std::int64_t columns() const { return nx_; }
  std::int64_t rows() const { return ny_; }

 private:
  double x0_ = 0, y0_ = 0, cell_ = 1;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> first_;  // cells + 1 offsets into ids_
  std::vector<std::uint32_t> ids_;
};

}  // namespace umbra::kernels::cpu
