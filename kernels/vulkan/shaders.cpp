#include "kernels/vulkan/shaders.hpp"

namespace umbra::kernels::gpu {
namespace {

// glslc -mfmt=c writes the words as a C initialiser list.
constexpr std::uint32_t kSemMarch[] =
#include "sem_march.spv.inc"
    ;

}  // namespace

std::span<const std::uint32_t> sem_march_spirv() { return kSemMarch; }

}  // namespace umbra::kernels::gpu
