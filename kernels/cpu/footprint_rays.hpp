#pragma once
#include <memory>

#include "kernels/footprint_ray_kernel.hpp"

namespace umbra::kernels {

std::unique_ptr<FootprintRayKernel> make_cpu_footprint_ray_kernel();

}  // namespace umbra::kernels
