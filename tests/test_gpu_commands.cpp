// gpu::Commands: fills, several dispatches and barriers in one submission, in order. The
// second dispatch reads what the first wrote, which only a barrier between them guarantees.
#include <gtest/gtest.h>

#ifdef UMBRA_HAVE_VULKAN
#include <cstring>
#include <numeric>
#include <vector>

#include "kernels/vulkan/gpu.hpp"
#include "test_add_spirv.hpp"

namespace umbra {
namespace {

using namespace kernels::gpu;

TEST(GpuCommandsVulkan, FillDispatchBarrierDispatchInOneSubmission) {
  std::shared_ptr<Device> device;
  try {
    device = Device::open(-1, 64ull << 20);
  } catch (const Unavailable& e) {
    GTEST_SKIP() << e.what();
  }
  constexpr std::uint32_t kCount = 1000;
  Buffer values = device->create_buffer(kCount * 4 + 64, "test values");
  const Pipeline add = device->create_pipeline(test_add_spirv(), 1, 8, {});
  const Buffer* buffers[] = {&values};
  const Bindings bindings = device->create_bindings(add, buffers);
  const std::uint32_t plus_three[] = {kCount, 3}, times_two_plus_one[] = {kCount, 1};
  Commands commands;
  commands.fill(values, 40)
      .barrier()
      .dispatch(add, bindings, plus_three, 8, (kCount + 63) / 64)
      .barrier()
      .dispatch(add, bindings, plus_three, 8, (kCount + 63) / 64)
      .barrier()
      .dispatch(add, bindings, times_two_plus_one, 8, (kCount + 63) / 64)
      .fill(values, 7, kCount * 4, 64);  // the tail past the counted values
  EXPECT_EQ(commands.size(), 8u);
  device->run(commands);
  std::vector<std::uint32_t> out(kCount + 16);
  device->download(values, 0, out.size() * 4,
                   [&](const std::byte* staging, std::uint64_t first, std::uint64_t bytes) {
                     std::memcpy(reinterpret_cast<std::byte*>(out.data()) + first, staging, bytes);
                   });
  for (std::uint32_t i = 0; i < kCount; ++i) ASSERT_EQ(out[i], 40u + 3u + 3u + 1u) << i;
  for (std::uint32_t i = kCount; i < kCount + 16; ++i) EXPECT_EQ(out[i], 7u) << i;
  EXPECT_THROW(device->run(Commands().fill(values, 1, 2, 4)), Error);  // not 4-byte aligned
}

}  // namespace
}  // namespace umbra
#else
TEST(GpuCommandsVulkan, BuiltWithoutVulkan) { GTEST_SKIP() << "this build has no Vulkan backend"; }
#endif
