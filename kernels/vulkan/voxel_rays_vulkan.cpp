#include "kernels/vulkan/voxel_rays_vulkan.hpp"

#include <cstring>
#include <vector>

#include "voxel_noisy_or_spirv.hpp"
#include "voxel_octomap_spirv.hpp"

namespace umbra::kernels {
namespace {

constexpr std::uint32_t kWorkgroup = 64;

struct NoisyOrPush {
  std::uint32_t rays;
  std::uint32_t mode;  // 0: the whole batch; 1: up to the rays' sums; 2: from the sums on
};

struct OctomapPush {
  std::uint32_t slots;
  float clamp_min, clamp_max;
};

// A device buffer that grows to the largest request and is reused below it.
struct GrowingBuffer {
  gpu::Buffer buffer;
  std::uint64_t capacity = 0;
  // True when it had to be reallocated (bindings must be rebuilt).
  bool ensure(gpu::Device& device, std::uint64_t bytes, const char* purpose) {
    bytes = std::max<std::uint64_t>(bytes, 4);
    if (bytes <= capacity) return false;
    buffer = {};
    capacity = bytes + bytes / 2;
    buffer = device.create_buffer(capacity, purpose);
    return true;
  }
};

template <class T>
void upload(gpu::Device& device, GrowingBuffer& b, std::span<const T> data) {
  if (!data.empty()) device.upload(b.buffer, data.data(), data.size_bytes());
}

std::uint32_t groups(std::size_t n) {
  return static_cast<std::uint32_t>((n + kWorkgroup - 1) / kWorkgroup);
}

class VulkanVoxelRayKernel final : public VoxelRayKernel {
 public:
  VulkanVoxelRayKernel(std::shared_ptr<gpu::Device> device, gpu::FallbackRule& fallback)
      : device_(std::move(device)), fallback_(fallback) {}

  void noisy_or(const VoxelRayBatch& batch, const NoisyOrRays& rays, std::span<const float> belief,
                std::span<std::int64_t> delta, const RaySumExchange* exchange) override {
    if (batch.rays() == 0) {
      if (exchange != nullptr) (*exchange)({});
      return;
    }
    // A device lost after the exchange cannot hand the batch to the CPU (the other processes
    // have moved on): with an exchange the GPU's failure is the run's.
    if (exchange != nullptr) {
      noisy_or_on_gpu(batch, rays, belief, delta, exchange);
      return;
    }
    fallback_.run([&] { noisy_or_on_gpu(batch, rays, belief, delta, nullptr); },
                  [&](Backend& cpu) {
                    cpu.get<VoxelRayKernel>().noisy_or(batch, rays, belief, delta, nullptr);
                  });
  }

  void octomap(const VoxelRayBatch& batch, std::span<const float> update, float clamp_min,
               float clamp_max, std::span<float> belief) override {
    if (batch.rays() == 0) return;
    fallback_.run([&] { octomap_on_gpu(batch, update, clamp_min, clamp_max, belief); },
                  [&](Backend& cpu) {
                    cpu.get<VoxelRayKernel>().octomap(batch, update, clamp_min, clamp_max, belief);
                  });
  }

 private:
  void check_range(std::size_t count, const char* what) const {
    if (count >= (std::uint64_t{1} << 32) || count * 4 > device_->info().max_storage_buffer_range)
      throw gpu::Unavailable(
          fmt::format("Vulkan: a voxel batch of {} {} exceeds the device's "
                      "largest storage buffer",
                      count, what));
  }

  void noisy_or_on_gpu(const VoxelRayBatch& batch, const NoisyOrRays& rays,
                       std::span<const float> belief, std::span<std::int64_t> delta,
                       const RaySumExchange* exchange) {
    const std::size_t n = batch.slots.size(), r = batch.rays();
    check_range(n, "ray-voxel incidences");
    if (noisy_pipeline_ == nullptr)
      noisy_pipeline_ = std::make_unique<gpu::Pipeline>(
          device_->create_pipeline(gpu::voxel_noisy_or_spirv(), 7, sizeof(NoisyOrPush), {}));
    bool rebind = ray_first_.ensure(*device_, (r + 1) * 4, "voxel ray offsets");
    rebind |= slots_.ensure(*device_, n * 4, "voxel ray slots");
    rebind |= belief_.ensure(*device_, belief.size() * 4, "voxel beliefs");
    rebind |= ratio_.ensure(*device_, r * 4, "voxel ray likelihood ratios");
    rebind |= weight_.ensure(*device_, r * 4, "voxel ray weights");
    rebind |= out_.ensure(*device_, n * 4, "voxel incidence deltas");
    rebind |= ray_sum_.ensure(*device_, r * 4, "voxel ray sums");
    if (rebind || !noisy_bound_) {
      const gpu::Buffer* buffers[] = {&ray_first_.buffer, &slots_.buffer,  &belief_.buffer,
                                      &ratio_.buffer,     &weight_.buffer, &out_.buffer,
                                      &ray_sum_.buffer};
      noisy_bindings_ = device_->create_bindings(*noisy_pipeline_, buffers);
      noisy_bound_ = true;
      octomap_bound_ = octomap_bound_ && !rebind;  // the buffers it shares may have moved
    }
    upload(*device_, ray_first_, batch.ray_first);
    upload(*device_, slots_, batch.slots);
    upload(*device_, belief_, belief);
    upload(*device_, ratio_, rays.ratio_minus_one);
    upload(*device_, weight_, rays.weight);
    NoisyOrPush push{static_cast<std::uint32_t>(r), exchange != nullptr ? 1u : 0u};
    device_->dispatch(*noisy_pipeline_, noisy_bindings_, &push, sizeof push, groups(r), 1);
    if (exchange != nullptr) {
      sums_.resize(r);
      device_->download(ray_sum_.buffer, 0, r * 4,
                        [&](const std::byte* staging, std::uint64_t first, std::uint64_t bytes) {
                          std::memcpy(reinterpret_cast<std::byte*>(sums_.data()) + first, staging,
                                      bytes);
                        });
      if (!(*exchange)(sums_)) return;
      upload(*device_, ray_sum_, std::span<const std::uint32_t>(sums_));
      push.mode = 2;
      device_->dispatch(*noisy_pipeline_, noisy_bindings_, &push, sizeof push, groups(r), 1);
    }
    incidence_.resize(n);
    device_->download(out_.buffer, 0, n * 4,
                      [&](const std::byte* staging, std::uint64_t first, std::uint64_t bytes) {
                        std::memcpy(reinterpret_cast<std::byte*>(incidence_.data()) + first,
                                    staging, bytes);
                      });
    for (std::size_t i = 0; i < n; ++i) delta[batch.slots[i]] += incidence_[i];
  }

  void octomap_on_gpu(const VoxelRayBatch& batch, std::span<const float> update, float clamp_min,
                      float clamp_max, std::span<float> belief) {
    const std::size_t n = batch.slots.size(), u = belief.size();
    check_range(n, "ray-voxel incidences");
    // Each voxel's rays in ray order (a counting sort by slot, stable in ray order).
    slot_first_.assign(u + 1, 0);
    for (const std::uint32_t s : batch.slots) ++slot_first_[s + 1];
    for (std::size_t s = 0; s < u; ++s) slot_first_[s + 1] += slot_first_[s];
    entry_ray_.resize(n);
    fill_.assign(slot_first_.begin(), slot_first_.end() - 1);
    for (std::size_t r = 0; r < batch.rays(); ++r)
      for (std::uint32_t i = batch.ray_first[r]; i < batch.ray_first[r + 1]; ++i)
        entry_ray_[fill_[batch.slots[i]]++] = static_cast<std::uint32_t>(r);
    if (octomap_pipeline_ == nullptr)
      octomap_pipeline_ = std::make_unique<gpu::Pipeline>(
          device_->create_pipeline(gpu::voxel_octomap_spirv(), 4, sizeof(OctomapPush), {}));
    bool rebind = slot_first_buffer_.ensure(*device_, (u + 1) * 4, "voxel slot offsets");
    rebind |= entry_ray_buffer_.ensure(*device_, n * 4, "voxel slot rays");
    rebind |= ratio_.ensure(*device_, update.size() * 4, "voxel ray updates");
    rebind |= belief_.ensure(*device_, u * 4, "voxel beliefs");
    if (rebind || !octomap_bound_) {
      const gpu::Buffer* buffers[] = {&slot_first_buffer_.buffer, &entry_ray_buffer_.buffer,
                                      &ratio_.buffer, &belief_.buffer};
      octomap_bindings_ = device_->create_bindings(*octomap_pipeline_, buffers);
      octomap_bound_ = true;
      noisy_bound_ = noisy_bound_ && !rebind;  // the buffers it shares may have moved
    }
    upload(*device_, slot_first_buffer_, std::span<const std::uint32_t>(slot_first_));
    upload(*device_, entry_ray_buffer_, std::span<const std::uint32_t>(entry_ray_));
    upload(*device_, ratio_, update);
    upload(*device_, belief_, std::span<const float>(belief));
    const OctomapPush push{static_cast<std::uint32_t>(u), clamp_min, clamp_max};
    device_->dispatch(*octomap_pipeline_, octomap_bindings_, &push, sizeof push, groups(u), 1);
    device_->download(belief_.buffer, 0, u * 4,
                      [&](const std::byte* staging, std::uint64_t first, std::uint64_t bytes) {
                        std::memcpy(reinterpret_cast<std::byte*>(belief.data()) + first, staging,
                                    bytes);
                      });
  }

  std::shared_ptr<gpu::Device> device_;
  gpu::FallbackRule& fallback_;
  std::unique_ptr<gpu::Pipeline> noisy_pipeline_, octomap_pipeline_;
  gpu::Bindings noisy_bindings_, octomap_bindings_;
  bool noisy_bound_ = false, octomap_bound_ = false;
  GrowingBuffer ray_first_, slots_, belief_, ratio_, weight_, out_, ray_sum_;
  std::vector<std::uint32_t> sums_;
  GrowingBuffer slot_first_buffer_, entry_ray_buffer_;
  std::vector<std::int32_t> incidence_;
  std::vector<std::uint32_t> slot_first_, entry_ray_, fill_;
};

}  // namespace

std::unique_ptr<VoxelRayKernel> make_vulkan_voxel_ray_kernel(std::shared_ptr<gpu::Device> device,
                                                             gpu::FallbackRule& fallback) {
  return std::make_unique<VulkanVoxelRayKernel>(std::move(device), fallback);
}

}  // namespace umbra::kernels
