#include "kernels/vulkan/footprint_rays_vulkan.hpp"

#include <algorithm>
#include <cstring>

#include "footprint_rays_spirv.hpp"

namespace umbra::kernels {
namespace {

constexpr std::uint32_t kWorkgroup = 64;
constexpr std::size_t kChunkPaths = 1 << 18;  // ~50 MB of device buffers per chunk

struct Push {
  std::uint32_t paths, footprints;
};

template <class T>
void download_into(gpu::Device& device, const gpu::Buffer& buffer, std::span<T> out) {
  device.download(buffer, 0, out.size_bytes(),
                  [&](const std::byte* staging, std::uint64_t first, std::uint64_t bytes) {
                    std::memcpy(reinterpret_cast<std::byte*>(out.data()) + first, staging, bytes);
                  });
}

class VulkanFootprintRayKernel final : public FootprintRayKernel {
 public:
  VulkanFootprintRayKernel(std::shared_ptr<gpu::Device> device, gpu::FallbackRule& fallback)
      : device_(std::move(device)), fallback_(fallback) {}

  void cross(const FootprintEdges& footprints, std::span<const float> paths,
             const FootprintCrossings& out) override {
    if (paths.empty() || footprints.footprints() == 0) {
      std::fill(out.count.begin(), out.count.end(), 0u);
      return;
    }
    fallback_.run(
        [&] { on_gpu(footprints, paths, out); },
        [&](Backend& cpu) { cpu.get<FootprintRayKernel>().cross(footprints, paths, out); });
  }

 private:
  void on_gpu(const FootprintEdges& fp, std::span<const float> paths,
              const FootprintCrossings& out) {
    gpu::Device& device = *device_;
    if (pipeline_ == nullptr)
      pipeline_ = std::make_unique<gpu::Pipeline>(
          device.create_pipeline(gpu::footprint_rays_spirv(), 8, sizeof(Push), {}));
    const std::size_t total = paths.size() / kFootprintPathFloats;
    const std::size_t chunk = std::min(total, kChunkPaths);
    const std::uint64_t slots = chunk * kFootprintRayCapacity;
    gpu::Buffer boxes = device.create_buffer(fp.boxes.size_bytes(), "footprint boxes");
    gpu::Buffer edge_first = device.create_buffer(fp.edge_first.size_bytes(), "footprint edges");
    gpu::Buffer edges =
        device.create_buffer(std::max<std::uint64_t>(fp.edges.size_bytes(), 4), "footprint edges");
    gpu::Buffer path_buffer = device.create_buffer(chunk * kFootprintPathFloats * 4, "paths");
    gpu::Buffer count = device.create_buffer(chunk * 4, "crossing counts");
    gpu::Buffer footprint = device.create_buffer(slots * 4, "crossing footprints");
    gpu::Buffer distance = device.create_buffer(slots * 4, "crossing distances");
    gpu::Buffer perimeter = device.create_buffer(slots * 4, "crossing perimeters");
    device.upload(boxes, fp.boxes.data(), fp.boxes.size_bytes());
    device.upload(edge_first, fp.edge_first.data(), fp.edge_first.size_bytes());
    if (!fp.edges.empty()) device.upload(edges, fp.edges.data(), fp.edges.size_bytes());
    const gpu::Buffer* buffers[] = {&boxes, &edge_first, &edges,    &path_buffer,
                                    &count, &footprint,  &distance, &perimeter};
    const gpu::Bindings bindings = device.create_bindings(*pipeline_, buffers);
    for (std::size_t first = 0; first < total; first += chunk) {
      const std::size_t n = std::min(chunk, total - first);
      device.upload(path_buffer, paths.data() + first * kFootprintPathFloats,
                    n * kFootprintPathFloats * 4);
      const Push push{static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(fp.footprints())};
      device.dispatch(*pipeline_, bindings, &push, sizeof push,
                      static_cast<std::uint32_t>((n + kWorkgroup - 1) / kWorkgroup), 1);
      const std::size_t s0 = first * kFootprintRayCapacity, sn = n * kFootprintRayCapacity;
      download_into(device, count, out.count.subspan(first, n));
      download_into(device, footprint, out.footprint.subspan(s0, sn));
      download_into(device, distance, out.distance.subspan(s0, sn));
      download_into(device, perimeter, out.perimeter.subspan(s0, sn));
    }
  }

  std::shared_ptr<gpu::Device> device_;
  gpu::FallbackRule& fallback_;
  std::unique_ptr<gpu::Pipeline> pipeline_;
};

}  // namespace

std::unique_ptr<FootprintRayKernel> make_vulkan_footprint_ray_kernel(
    std::shared_ptr<gpu::Device> device, gpu::FallbackRule& fallback) {
  return std::make_unique<VulkanFootprintRayKernel>(std::move(device), fallback);
}

}  // namespace umbra::kernels
