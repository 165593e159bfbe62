// The structs the host shares with the SEM shader have the layout glslc gave them: the offsets
// and array strides are read back from the embedded SPIR-V itself and compared with C++'s.
#include <gtest/gtest.h>

#include <cstddef>
#include <map>
#include <vector>

#ifdef UMBRA_HAVE_VULKAN
#include "kernels/vulkan/sem_gpu_layout.h"
#include "kernels/vulkan/shaders.hpp"

namespace umbra {
namespace {

// Just enough SPIR-V reflection: bindings, push constants, struct member offsets, strides.
class SpirvLayout {
 public:
  explicit SpirvLayout(std::span<const std::uint32_t> words) {
    EXPECT_EQ(words[0], 0x07230203u) << "not SPIR-V";
    for (std::size_t i = 5; i < words.size();) {
      const std::uint32_t count = words[i] >> 16, op = words[i] & 0xffffu;
      const std::uint32_t* w = &words[i];
      if (op == kOpDecorate && count >= 4) decorations_[w[1]][w[2]] = w[3];
      if (op == kOpMemberDecorate && count >= 5 && w[3] == kOffset) offsets_[w[1]][w[2]] = w[4];
      if (op == kOpTypeStruct) members_[w[1]].assign(w + 2, w + count);
      if (op == kOpTypeRuntimeArray) element_[w[1]] = w[2];
      if (op == kOpTypePointer) pointee_[w[1]] = w[3];
      if (op == kOpVariable) {
        variable_type_[w[2]] = w[1];
        storage_[w[2]] = w[3];
      }
      i += count;
    }
  }

  // The struct of a buffer binding's runtime array elements, with the array's stride.
  std::pair<std::uint32_t, std::uint32_t> array_element(std::uint32_t binding) const {
    for (const auto& [id, decorations] : decorations_) {
      auto b = decorations.find(kBinding);
      if (b == decorations.end() || b->second != binding || !variable_type_.count(id)) continue;
      const std::uint32_t block = pointee_.at(variable_type_.at(id));
      const std::uint32_t array = members_.at(block).at(0);
      return {element_.at(array), decorations_.at(array).at(kArrayStride)};
    }
    ADD_FAILURE() << "no binding " << binding;
    return {0, 0};
  }
  // The struct inside the push-constant block.
  std::uint32_t push_constant_struct() const {
    for (const auto& [id, storage] : storage_)
      if (storage == kPushConstant) return members_.at(pointee_.at(variable_type_.at(id))).at(0);
    ADD_FAILURE() << "no push constants";
    return 0;
  }
  std::vector<std::uint32_t> member_offsets(std::uint32_t type) const {
    std::vector<std::uint32_t> result;
    for (std::size_t m = 0; m < members_.at(type).size(); ++m)
      result.push_back(offsets_.at(type).at(static_cast<std::uint32_t>(m)));
    return result;
  }

 private:
  static constexpr std::uint32_t kOpTypeRuntimeArray = 29, kOpTypeStruct = 30, kOpTypePointer = 32,
                                 kOpVariable = 59, kOpDecorate = 71, kOpMemberDecorate = 72;
  static constexpr std::uint32_t kArrayStride = 6, kBinding = 33, kOffset = 35, kPushConstant = 9;
  std::map<std::uint32_t, std::map<std::uint32_t, std::uint32_t>> decorations_, offsets_;
  std::map<std::uint32_t, std::vector<std::uint32_t>> members_;
  std::map<std::uint32_t, std::uint32_t> element_, pointee_, variable_type_, storage_;
};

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
