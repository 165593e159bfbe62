#pragma once
// The Vulkan implementation of the footprint crossing family (shader footprint_rays.comp): the
// same bits as the CPU's (tests/test_heights_parity.cpp). Paths go in chunks of bounded device
// memory; work that does not fit the budget goes to the fallback by the one rule (FallbackRule).
#include <memory>

#include "kernels/footprint_ray_kernel.hpp"
#include "kernels/vulkan/fallback_rule.hpp"
#include "kernels/vulkan/gpu.hpp"

namespace umbra::kernels {

std::unique_ptr<FootprintRayKernel> make_vulkan_footprint_ray_kernel(
    std::shared_ptr<gpu::Device> device, gpu::FallbackRule& fallback);

}  // namespace umbra::kernels
