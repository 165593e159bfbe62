// The structs the host shares with the SEM shader have the layout glslc gave them: the offsets
// and array strides are read back from the embedded SPIR-V itself and compared with C++'s.
#include <gtest/gtest.h>

#include <cstddef>
#include <map>
#include <vector>

#ifdef UMBRA_HAVE_VULKAN
#include "kernels/vulkan/sem_gpu_layout.h"
#include "sem_march_spirv.hpp"
#include "tests/spirv_layout.hpp"

namespace umbra {
namespace {

using test::SpirvLayout;

using Offsets = std::vector<std::uint32_t>;

TEST(GpuLayout, BufferStructsMatchTheShader) {
  const SpirvLayout spirv(kernels::gpu::sem_march_spirv());
  auto [target, target_stride] = spirv.array_element(3);
  EXPECT_EQ(target_stride, sizeof(SemTarget));
  EXPECT_EQ(spirv.member_offsets(target),
            (Offsets{offsetof(SemTarget, row), offsetof(SemTarget, col),
                     offsetof(SemTarget, observer_height)}));
  auto [checkpoint, checkpoint_stride] = spirv.array_element(1);
  EXPECT_EQ(checkpoint_stride, sizeof(SemCheckpoint));
  EXPECT_EQ(spirv.member_offsets(checkpoint),
            (Offsets{offsetof(SemCheckpoint, d_row), offsetof(SemCheckpoint, d_col),
                     offsetof(SemCheckpoint, inverse_distance)}));
  auto [level, level_stride] = spirv.array_element(5);
  EXPECT_EQ(level_stride, sizeof(SemPyramidLevel));
  EXPECT_EQ(spirv.member_offsets(level),
            (Offsets{offsetof(SemPyramidLevel, offset), offsetof(SemPyramidLevel, width),
                     offsetof(SemPyramidLevel, height)}));
  EXPECT_EQ(spirv.array_element(0).second, sizeof(float));              // heights
  EXPECT_EQ(spirv.array_element(6).second, sizeof(float));              // tangents
  EXPECT_EQ(spirv.array_element(7).second, 2 * sizeof(std::uint32_t));  // (argmax, nodata)
}

TEST(GpuLayout, PushConstantsMatchTheShader) {
  const SpirvLayout spirv(kernels::gpu::sem_march_spirv());
  EXPECT_EQ(spirv.member_offsets(spirv.push_constant_struct()),
            (Offsets{offsetof(SemParams, target_count), offsetof(SemParams, first_azimuth),
                     offsetof(SemParams, ray_stride), offsetof(SemParams, grid_width),
                     offsetof(SemParams, grid_height), offsetof(SemParams, pyramid_levels),
                     offsetof(SemParams, global_max)}));
  EXPECT_EQ(sizeof(SemParams), 7 * 4u);
  EXPECT_LE(sizeof(SemParams), 128u);  // the smallest push-constant space Vulkan guarantees
}

}  // namespace
}  // namespace umbra
#else
TEST(GpuLayout, BuiltWithoutVulkan) { GTEST_SKIP() << "this build has no Vulkan backend"; }
#endif
