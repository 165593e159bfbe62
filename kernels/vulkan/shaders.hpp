#pragma once
// SPIR-V of the compute shaders, compiled from kernels/vulkan/shaders/*.comp by glslc at build
// time and embedded in the binary: nothing is looked up at run time.
#include <cstdint>
#include <span>

namespace umbra::kernels::gpu {

std::span<const std::uint32_t> sem_march_spirv();

}  // namespace umbra::kernels::gpu
