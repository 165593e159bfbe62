#pragma once
// Just enough SPIR-V reflection for the layout tests of every Vulkan kernel: bindings, push
// constants, struct member offsets and array strides, read from the embedded SPIR-V itself.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <span>
#include <utility>
#include <vector>

namespace umbra::test {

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

}  // namespace umbra::test
