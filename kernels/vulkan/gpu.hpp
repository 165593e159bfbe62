#pragma once
// A small compute-only view of one Vulkan device: storage buffers with staging, pipelines from
// embedded SPIR-V, one queue, synchronous dispatch. No Vulkan header leaks out of it, so the
// kernels built on it compile fast and read like the algorithm.
//
// Not thread-safe: one caller drives a Device at a time (umbra's kernels batch their work).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"

namespace umbra::kernels::gpu {

// Vulkan cannot run here: no loader, no device, or not enough device memory. `--backend auto`
// falls back to the CPU on it; `--backend vulkan` reports it.
class Unavailable : public Error {
 public:
  using Error::Error;
};

struct DeviceInfo {
  int index = 0;  // position in `umbra devices`, for --device
  std::string name;
  std::string type;  // discrete, integrated, virtual, cpu, other
  std::string api_version;
  std::string driver;
  std::uint64_t device_local_bytes = 0;  // largest device-local heap
  std::uint32_t max_workgroup_invocations = 0;
  std::uint32_t max_workgroup_count_x = 0;
  std::uint32_t max_workgroup_count_y = 0;
  std::uint64_t max_storage_buffer_range = 0;
  std::uint32_t max_storage_buffers_per_stage = 0;
  std::uint32_t subgroup_size = 0;
  bool is_cpu() const { return type == "cpu"; }
};

// Every Vulkan device of this machine; throws Unavailable when there is no loader or instance.
std::vector<DeviceInfo> list_devices();
// The device umbra picks when none is named: first discrete GPU, else integrated, else
// virtual, else any other, else a CPU device (lavapipe). -1 when the list is empty.
int preferred_device(const std::vector<DeviceInfo>& devices);

class Device;

class Buffer {
 public:
  Buffer();
  ~Buffer();
  Buffer(Buffer&&) noexcept;
  Buffer& operator=(Buffer&&) noexcept;
  std::uint64_t bytes() const;

 private:
  friend class Device;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class Pipeline {
 public:
  Pipeline();
  ~Pipeline();
  Pipeline(Pipeline&&) noexcept;
  Pipeline& operator=(Pipeline&&) noexcept;

 private:
  friend class Device;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The buffers bound to one pipeline's bindings 0..n-1.
class Bindings {
 public:
  Bindings();
  ~Bindings();
  Bindings(Bindings&&) noexcept;
  Bindings& operator=(Bindings&&) noexcept;

 private:
  friend class Device;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct SpecConstant {
  std::uint32_t id;
  std::uint32_t value;
};

// Callbacks that fill (upload) or read (download) one staged chunk: `bytes` bytes starting at
// byte `first` of the transfer.
using FillChunk = std::function<void(std::byte* staging, std::uint64_t first, std::uint64_t bytes)>;
using ReadChunk =
    std::function<void(const std::byte* staging, std::uint64_t first, std::uint64_t bytes)>;

// Steps recorded into one submission and run in order by Device::run(): dispatches, buffer
// fills and barriers. A multi-pass kernel (a voxel update: accumulate, then apply) records its
// passes with a barrier between them and waits once.
class Commands {
 public:
  static constexpr std::uint64_t kWholeBuffer = ~std::uint64_t{0};
  // Sets `bytes` bytes of `buffer` from `offset` (both multiples of 4) to the 32-bit `value`.
  Commands& fill(const Buffer& buffer, std::uint32_t value, std::uint64_t offset = 0,
                 std::uint64_t bytes = kWholeBuffer);
  Commands& dispatch(const Pipeline& pipeline, const Bindings& bindings, const void* push_constants,
                     std::uint32_t push_constant_bytes, std::uint32_t groups_x,
                     std::uint32_t groups_y = 1);
  // Every write recorded before it is visible to every read and write recorded after it.
  Commands& barrier();
  std::size_t size() const { return steps_.size(); }

 private:
  friend class Device;
  struct Step {
    enum class Kind { fill, dispatch, barrier } kind = Kind::barrier;
    const Buffer* buffer = nullptr;
    std::uint32_t value = 0;
    std::uint64_t offset = 0, bytes = 0;
    const Pipeline* pipeline = nullptr;
    const Bindings* bindings = nullptr;
    std::vector<std::uint8_t> push;
    std::uint32_t groups_x = 0, groups_y = 0;
  };
  std::vector<Step> steps_;
};

class Device {
 public:
  // index: a position in list_devices(), or -1 for preferred_device(). budget_bytes bounds the
  // device memory of all buffers together (0: three quarters of the largest device-local heap).
  static std::shared_ptr<Device> open(int index, std::uint64_t budget_bytes);
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  const DeviceInfo& info() const;
  std::uint64_t budget_bytes() const;
  std::uint64_t allocated_bytes() const;

  // A device-local storage buffer; throws Unavailable naming `purpose` when it would exceed
  // the budget or the device is out of memory.
  Buffer create_buffer(std::uint64_t bytes, std::string_view purpose);
  void upload(Buffer& buffer, std::uint64_t offset, std::uint64_t bytes, const FillChunk& fill);
  void upload(Buffer& buffer, const void* data, std::uint64_t bytes, std::uint64_t offset = 0);
  void download(const Buffer& buffer, std::uint64_t offset, std::uint64_t bytes,
                const ReadChunk& read);

  Pipeline create_pipeline(std::span<const std::uint32_t> spirv, std::uint32_t buffer_count,
                           std::uint32_t push_constant_bytes,
                           std::span<const SpecConstant> constants);
  Bindings create_bindings(const Pipeline& pipeline, std::span<const Buffer* const> buffers);
  // Runs groups_x x groups_y workgroups and waits for them.
  void dispatch(const Pipeline& pipeline, const Bindings& bindings, const void* push_constants,
                std::uint32_t push_constant_bytes, std::uint32_t groups_x, std::uint32_t groups_y);
  // Runs every recorded step in one submission, in order, and waits for them.
  void run(const Commands& commands);

 private:
  Device();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace umbra::kernels::gpu
