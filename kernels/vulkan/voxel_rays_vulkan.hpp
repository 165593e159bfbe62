#pragma once
// The Vulkan implementation of the voxel ray family (shaders voxel_noisy_or.comp and
// voxel_octomap.comp): the same bits as the CPU's (tests/test_voxel_parity.cpp). Buffers grow
// to the largest batch and are reused; a batch that does not fit the device's budget goes to
// the fallback by the one rule (FallbackRule).
#include <memory>

#include "kernels/voxel_ray_kernel.hpp"
#include "kernels/vulkan/fallback_rule.hpp"
#include "kernels/vulkan/gpu.hpp"

namespace umbra::kernels {

std::unique_ptr<VoxelRayKernel> make_vulkan_voxel_ray_kernel(std::shared_ptr<gpu::Device> device,
                                                             gpu::FallbackRule& fallback);

}  // namespace umbra::kernels
