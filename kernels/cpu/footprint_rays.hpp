#pragma once
#include <cstddef>
#include <memory>
#include <span>

#include "kernels/footprint_ray_kernel.hpp"

namespace umbra::kernels {

std::unique_ptr<FootprintRayKernel> make_cpu_footprint_ray_kernel();

namespace cpu {
// From this many footprints the kernel looks candidates up in a grid (kernels/cpu/
// footprint_grid.hpp) instead of testing every footprint's box: the same results either way.
inline constexpr std::size_t kFootprintGridMin = 32;
// The kernel's work, with the grid or testing every footprint (for tests).
void cross_footprints(const FootprintEdges& footprints, std::span<const float> paths,
                      const FootprintCrossings& out, bool use_grid);
}  // namespace cpu

}  // namespace umbra::kernels
