#pragma once
// The CPU (TBB) implementation of the voxel ray family: the reference.
#include <memory>

#include "kernels/voxel_ray_kernel.hpp"

namespace umbra::kernels {

std::unique_ptr<VoxelRayKernel> make_cpu_voxel_ray_kernel();

}  // namespace umbra::kernels
