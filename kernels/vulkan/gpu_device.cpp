// The only file that speaks Vulkan (through Vulkan-Hpp's RAII handles). The loader is opened at
// run time (vk::raii::Context), so an umbra binary starts on machines with no Vulkan at all and
// reports that in one line instead.
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <vulkan/vulkan_raii.hpp>

#include "kernels/vulkan/gpu.hpp"

namespace umbra::kernels::gpu {
namespace {

// Host-visible buffer every transfer goes through, in chunks of at most this size.
constexpr std::uint64_t kStagingBytes = 32ull << 20;

std::string type_name(vk::PhysicalDeviceType type) {
  switch (type) {
    case vk::PhysicalDeviceType::eDiscreteGpu:
      return "discrete";
    case vk::PhysicalDeviceType::eIntegratedGpu:
      return "integrated";
    case vk::PhysicalDeviceType::eVirtualGpu:
      return "virtual";
    case vk::PhysicalDeviceType::eCpu:
      return "cpu";
    default:
      return "other";
  }
}

int type_rank(const std::string& type) {
  if (type == "discrete") return 0;
  if (type == "integrated") return 1;
  if (type == "virtual") return 2;
  if (type == "other") return 3;
  return 4;  // cpu
}

std::string version_string(std::uint32_t v) {
  return fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(v), VK_API_VERSION_MINOR(v),
                     VK_API_VERSION_PATCH(v));
}

DeviceInfo describe(const vk::raii::PhysicalDevice& physical, int index) {
  const vk::PhysicalDeviceProperties props = physical.getProperties();
  DeviceInfo info;
  info.index = index;
  info.name = props.deviceName.data();
  info.type = type_name(props.deviceType);
  info.api_version = version_string(props.apiVersion);
  info.max_workgroup_invocations = props.limits.maxComputeWorkGroupInvocations;
  info.max_workgroup_count_x = props.limits.maxComputeWorkGroupCount[0];
  info.max_workgroup_count_y = props.limits.maxComputeWorkGroupCount[1];
  info.max_storage_buffer_range = props.limits.maxStorageBufferRange;
  info.max_storage_buffers_per_stage = props.limits.maxPerStageDescriptorStorageBuffers;
  if (props.apiVersion >= VK_API_VERSION_1_2) {
    const auto chain =
        physical.getProperties2<vk::PhysicalDeviceProperties2, vk::PhysicalDeviceSubgroupProperties,
                                vk::PhysicalDeviceDriverProperties>();
    info.subgroup_size = chain.get<vk::PhysicalDeviceSubgroupProperties>().subgroupSize;
    const auto& driver = chain.get<vk::PhysicalDeviceDriverProperties>();
    info.driver = fmt::format("{} {}", driver.driverName.data(), driver.driverInfo.data());
  } else {
    const auto chain =
        physical
            .getProperties2<vk::PhysicalDeviceProperties2, vk::PhysicalDeviceSubgroupProperties>();
    info.subgroup_size = chain.get<vk::PhysicalDeviceSubgroupProperties>().subgroupSize;
    info.driver = fmt::format("driver version {:#x}", props.driverVersion);
  }
  const vk::PhysicalDeviceMemoryProperties memory = physical.getMemoryProperties();
  for (std::uint32_t h = 0; h < memory.memoryHeapCount; ++h)
    if (memory.memoryHeaps[h].flags & vk::MemoryHeapFlagBits::eDeviceLocal)
      info.device_local_bytes =
          std::max<std::uint64_t>(info.device_local_bytes, memory.memoryHeaps[h].size);
  return info;
}

bool validation_wanted() {
#ifndef NDEBUG
  return true;
#else
  const char* env = std::getenv("UMBRA_VULKAN_VALIDATION");
  return env != nullptr && std::string_view(env) == "1";
#endif
}

// Context and instance: the loader is opened here.
struct Instance {
  vk::raii::Context context;
  vk::raii::Instance instance{nullptr};
  bool validation = false;

  Instance() {
    const vk::ApplicationInfo app("umbra", 1, "umbra", 1, VK_API_VERSION_1_1);
    std::vector<const char*> layers;
    if (validation_wanted())
      for (const vk::LayerProperties& layer : context.enumerateInstanceLayerProperties())
        if (std::string_view(layer.layerName.data()) == "VK_LAYER_KHRONOS_validation") {
          layers.push_back("VK_LAYER_KHRONOS_validation");
          validation = true;
        }
    instance = vk::raii::Instance(context, vk::InstanceCreateInfo({}, &app, layers, {}));
  }
};

// Runs `body`, turning Vulkan's exceptions into umbra's: a missing loader or device is
// Unavailable, so `--backend auto` can fall back to the CPU.
template <class Body>
auto guarded(std::string_view what, Body&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const vk::OutOfDeviceMemoryError&) {
    throw Unavailable(fmt::format("Vulkan: {}: out of device memory", what));
  } catch (const vk::OutOfHostMemoryError&) {
    throw Unavailable(fmt::format("Vulkan: {}: out of host memory", what));
  } catch (const vk::InitializationFailedError& e) {
    throw Unavailable(fmt::format("Vulkan: {}: initialisation failed ({})", what, e.what()));
  } catch (const vk::IncompatibleDriverError&) {
    throw Unavailable(fmt::format(
        "Vulkan: {}: no usable driver (install the GPU's Vulkan driver, or mesa-vulkan-drivers "
        "for the CPU device)",
        what));
  } catch (const vk::SystemError& e) {
    throw Error(fmt::format("Vulkan: {}: {}", what, e.what()));
  } catch (const Error&) {
    throw;
  } catch (const std::runtime_error& e) {  // vk::raii::Context: the loader library is missing
    throw Unavailable(
        fmt::format("Vulkan: cannot load libvulkan.so.1 ({}); install libvulkan1 and a driver "
                    "(mesa-vulkan-drivers for the CPU device)",
                    e.what()));
  }
}

std::optional<std::uint32_t> find_memory_type(const vk::PhysicalDeviceMemoryProperties& memory,
                                              std::uint32_t allowed,
                                              vk::MemoryPropertyFlags wanted) {
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i)
    if ((allowed & (1u << i)) && (memory.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
  return std::nullopt;
}

}  // namespace

std::vector<DeviceInfo> list_devices() {
  return guarded("listing devices", [] {
    Instance inst;
    std::vector<DeviceInfo> devices;
    vk::raii::PhysicalDevices physicals(inst.instance);
    for (std::size_t i = 0; i < physicals.size(); ++i)
      devices.push_back(describe(physicals[i], static_cast<int>(i)));
    return devices;
  });
}

int preferred_device(const std::vector<DeviceInfo>& devices) {
  int best = -1;
  for (const DeviceInfo& d : devices)
    if (best < 0 || type_rank(d.type) < type_rank(devices[best].type)) best = d.index;
  return best;
}

struct Buffer::Impl {
  vk::raii::Buffer buffer{nullptr};
  vk::raii::DeviceMemory memory{nullptr};
  std::uint64_t bytes = 0;
  std::uint64_t* allocated = nullptr;  // the device's counter; the device outlives its buffers
  ~Impl() {
    if (allocated != nullptr) *allocated -= bytes;
  }
};

struct Pipeline::Impl {
  vk::raii::ShaderModule shader{nullptr};
  vk::raii::DescriptorSetLayout set_layout{nullptr};
  vk::raii::PipelineLayout layout{nullptr};
  vk::raii::Pipeline pipeline{nullptr};
  std::uint32_t buffer_count = 0;
  std::uint32_t push_constant_bytes = 0;
};

struct Bindings::Impl {
  vk::raii::DescriptorPool pool{nullptr};
  vk::raii::DescriptorSet set{nullptr};
};

#define UMBRA_GPU_MOVABLE(Type)          \
  Type::Type() = default;                \
  Type::~Type() = default;               \
  Type::Type(Type&&) noexcept = default; \
  Type& Type::operator=(Type&&) noexcept = default;
UMBRA_GPU_MOVABLE(Buffer)
UMBRA_GPU_MOVABLE(Pipeline)
UMBRA_GPU_MOVABLE(Bindings)
#undef UMBRA_GPU_MOVABLE

std::uint64_t Buffer::bytes() const { return impl_ ? impl_->bytes : 0; }

struct Device::Impl {
  Instance inst;
  vk::raii::PhysicalDevice physical{nullptr};
  DeviceInfo info;
  vk::PhysicalDeviceMemoryProperties memory;
  std::uint32_t queue_family = 0;
  vk::raii::Device device{nullptr};
  vk::raii::Queue queue{nullptr};
  vk::raii::CommandPool pool{nullptr};
  vk::raii::CommandBuffer commands{nullptr};
  vk::raii::Fence fence{nullptr};
  vk::raii::Buffer staging{nullptr};
  vk::raii::DeviceMemory staging_memory{nullptr};
  std::byte* staging_map = nullptr;
  std::uint64_t staging_bytes = 0;
  std::uint64_t budget = 0;
  std::uint64_t allocated = 0;

  // Records one command buffer, submits it and waits. Every submission starts with a full
  // memory barrier, so a transfer sees the previous dispatch's writes and vice versa.
  template <class Record>
  void submit(Record&& record) {
    commands.reset();
    commands.begin(vk::CommandBufferBeginInfo(vk::CommandBufferUsageFlagBits::eOneTimeSubmit));
    const vk::MemoryBarrier all(vk::AccessFlagBits::eMemoryWrite,
                                vk::AccessFlagBits::eMemoryRead | vk::AccessFlagBits::eMemoryWrite);
    commands.pipelineBarrier(vk::PipelineStageFlagBits::eAllCommands,
                             vk::PipelineStageFlagBits::eAllCommands, {}, all, {}, {});
    record();
    const vk::MemoryBarrier to_host(vk::AccessFlagBits::eMemoryWrite,
                                    vk::AccessFlagBits::eHostRead);
    commands.pipelineBarrier(vk::PipelineStageFlagBits::eAllCommands,
                             vk::PipelineStageFlagBits::eHost, {}, to_host, {}, {});
    commands.end();
    const vk::CommandBuffer raw = *commands;
    queue.submit(vk::SubmitInfo({}, {}, raw), *fence);
    if (device.waitForFences(*fence, VK_TRUE, std::numeric_limits<std::uint64_t>::max()) !=
        vk::Result::eSuccess)
      throw Error("Vulkan: waiting for the device failed");
    device.resetFences(*fence);
  }
};

Device::Device() : impl_(std::make_unique<Impl>()) {}
Device::~Device() = default;

std::shared_ptr<Device> Device::open(int index, std::uint64_t budget_bytes) {
  return guarded("opening the device", [&] {
    std::shared_ptr<Device> device(new Device());
    Impl& d = *device->impl_;
    vk::raii::PhysicalDevices physicals(d.inst.instance);
    std::vector<DeviceInfo> devices;
    for (std::size_t i = 0; i < physicals.size(); ++i)
      devices.push_back(describe(physicals[i], static_cast<int>(i)));
    if (devices.empty())
      throw Unavailable(
          "Vulkan: no device found (for the CPU device: apt-get install mesa-vulkan-drivers)");
    const int chosen = index < 0 ? preferred_device(devices) : index;
    if (chosen >= static_cast<int>(devices.size()))
      throw Error(
          fmt::format("--device {}: this machine has {} Vulkan device(s), 0 to {} (see "
                      "`umbra devices`)",
                      index, devices.size(), devices.size() - 1));
    d.physical = std::move(physicals[static_cast<std::size_t>(chosen)]);
    d.info = devices[static_cast<std::size_t>(chosen)];
    d.memory = d.physical.getMemoryProperties();
    if (d.info.max_storage_buffers_per_stage < 8)
      throw Unavailable(
          fmt::format("Vulkan: {} binds only {} storage buffers per shader (8 needed)", d.info.name,
                      d.info.max_storage_buffers_per_stage));

    const auto families = d.physical.getQueueFamilyProperties();
    std::optional<std::uint32_t> family;
    for (std::uint32_t f = 0; f < families.size() && !family; ++f)
      if (families[f].queueFlags & vk::QueueFlagBits::eCompute) family = f;
    if (!family) throw Unavailable(fmt::format("Vulkan: {} has no compute queue", d.info.name));
    d.queue_family = *family;
    const float priority = 1.0f;
    const vk::DeviceQueueCreateInfo queue_info({}, d.queue_family, 1, &priority);
    d.device = vk::raii::Device(d.physical, vk::DeviceCreateInfo({}, queue_info));
    d.queue = d.device.getQueue(d.queue_family, 0);
    d.pool = vk::raii::CommandPool(
        d.device, vk::CommandPoolCreateInfo(vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                            d.queue_family));
    vk::raii::CommandBuffers buffers(
        d.device, vk::CommandBufferAllocateInfo(*d.pool, vk::CommandBufferLevel::ePrimary, 1));
    d.commands = std::move(buffers[0]);
    d.fence = vk::raii::Fence(d.device, vk::FenceCreateInfo());

    d.budget = budget_bytes > 0 ? budget_bytes : d.info.device_local_bytes / 4 * 3;
    d.staging_bytes = kStagingBytes;
    d.staging =
        vk::raii::Buffer(d.device, vk::BufferCreateInfo({}, d.staging_bytes,
                                                        vk::BufferUsageFlagBits::eTransferSrc |
                                                            vk::BufferUsageFlagBits::eTransferDst));
    const vk::MemoryRequirements req = d.staging.getMemoryRequirements();
    const auto visible =
        vk::MemoryPropertyFlagBits::eHostVisible | vk::MemoryPropertyFlagBits::eHostCoherent;
    std::optional<std::uint32_t> type = find_memory_type(
        d.memory, req.memoryTypeBits, visible | vk::MemoryPropertyFlagBits::eHostCached);
    if (!type) type = find_memory_type(d.memory, req.memoryTypeBits, visible);
    if (!type) throw Unavailable(fmt::format("Vulkan: {} has no host-visible memory", d.info.name));
    d.staging_memory = vk::raii::DeviceMemory(d.device, vk::MemoryAllocateInfo(req.size, *type));
    d.staging.bindMemory(*d.staging_memory, 0);
    d.staging_map = static_cast<std::byte*>(d.staging_memory.mapMemory(0, d.staging_bytes));
    return device;
  });
}

const DeviceInfo& Device::info() const { return impl_->info; }
std::uint64_t Device::budget_bytes() const { return impl_->budget; }
std::uint64_t Device::allocated_bytes() const { return impl_->allocated; }

Buffer Device::create_buffer(std::uint64_t bytes, std::string_view purpose) {
  Impl& d = *impl_;
  const std::uint64_t size = std::max<std::uint64_t>(bytes, 4);  // Vulkan has no empty buffers
  if (size > d.info.max_storage_buffer_range)
    throw Unavailable(fmt::format(
        "Vulkan: the {} need {:.1f} MiB in one buffer; {} binds at most "
        "{:.1f} MiB (use --max-distance for smaller tiles)",
        purpose, size / 1048576.0, d.info.name, d.info.max_storage_buffer_range / 1048576.0));
  if (d.allocated + size > d.budget)
    throw Unavailable(fmt::format(
        "Vulkan: the {} need {:.1f} MiB of device memory, {:.1f} MiB of the {:.1f} MiB budget are "
        "left (raise --gpu-memory, or use --max-distance for smaller tiles)",
        purpose, size / 1048576.0, (d.budget - d.allocated) / 1048576.0, d.budget / 1048576.0));
  return guarded(fmt::format("allocating {:.1f} MiB for the {}", size / 1048576.0, purpose), [&] {
    Buffer result;
    result.impl_ = std::make_unique<Buffer::Impl>();
    Buffer::Impl& b = *result.impl_;
    b.buffer =
        vk::raii::Buffer(d.device, vk::BufferCreateInfo({}, size,
                                                        vk::BufferUsageFlagBits::eStorageBuffer |
                                                            vk::BufferUsageFlagBits::eTransferDst |
                                                            vk::BufferUsageFlagBits::eTransferSrc));
    const vk::MemoryRequirements req = b.buffer.getMemoryRequirements();
    const std::optional<std::uint32_t> type =
        find_memory_type(d.memory, req.memoryTypeBits, vk::MemoryPropertyFlagBits::eDeviceLocal);
    if (!type) throw Unavailable(fmt::format("Vulkan: {} has no device-local memory", d.info.name));
    b.memory = vk::raii::DeviceMemory(d.device, vk::MemoryAllocateInfo(req.size, *type));
    b.buffer.bindMemory(*b.memory, 0);
    b.bytes = size;
    b.allocated = &d.allocated;
    d.allocated += size;
    return result;
  });
}

void Device::upload(Buffer& buffer, std::uint64_t offset, std::uint64_t bytes,
                    const FillChunk& fill) {
  Impl& d = *impl_;
  if (offset + bytes > buffer.bytes())
    throw Error(fmt::format("internal: upload of {} bytes at {} into a {}-byte buffer", bytes,
                            offset, buffer.bytes()));
  for (std::uint64_t first = 0; first < bytes; first += d.staging_bytes) {
    const std::uint64_t n = std::min(d.staging_bytes, bytes - first);
    fill(d.staging_map, first, n);
    d.submit([&] {
      d.commands.copyBuffer(*d.staging, *buffer.impl_->buffer,
                            vk::BufferCopy(0, offset + first, n));
    });
  }
}

void Device::upload(Buffer& buffer, const void* data, std::uint64_t bytes, std::uint64_t offset) {
  const auto* source = static_cast<const std::byte*>(data);
  upload(buffer, offset, bytes, [&](std::byte* staging, std::uint64_t first, std::uint64_t n) {
    std::memcpy(staging, source + first, n);
  });
}

void Device::download(const Buffer& buffer, std::uint64_t offset, std::uint64_t bytes,
                      const ReadChunk& read) {
  Impl& d = *impl_;
  if (offset + bytes > buffer.bytes())
    throw Error(fmt::format("internal: download of {} bytes at {} from a {}-byte buffer", bytes,
                            offset, buffer.bytes()));
  for (std::uint64_t first = 0; first < bytes; first += d.staging_bytes) {
    const std::uint64_t n = std::min(d.staging_bytes, bytes - first);
    d.submit([&] {
      d.commands.copyBuffer(*buffer.impl_->buffer, *d.staging,
                            vk::BufferCopy(offset + first, 0, n));
    });
    read(d.staging_map, first, n);
  }
}

Pipeline Device::create_pipeline(std::span<const std::uint32_t> spirv, std::uint32_t buffer_count,
                                 std::uint32_t push_constant_bytes,
                                 std::span<const SpecConstant> constants) {
  Impl& d = *impl_;
  return guarded("building a compute pipeline", [&] {
    Pipeline result;
    result.impl_ = std::make_unique<Pipeline::Impl>();
    Pipeline::Impl& p = *result.impl_;
    p.buffer_count = buffer_count;
    p.push_constant_bytes = push_constant_bytes;
    p.shader = vk::raii::ShaderModule(
        d.device, vk::ShaderModuleCreateInfo({}, spirv.size_bytes(), spirv.data()));
    std::vector<vk::DescriptorSetLayoutBinding> bindings;
    for (std::uint32_t i = 0; i < buffer_count; ++i)
      bindings.emplace_back(i, vk::DescriptorType::eStorageBuffer, 1,
                            vk::ShaderStageFlagBits::eCompute);
    p.set_layout =
        vk::raii::DescriptorSetLayout(d.device, vk::DescriptorSetLayoutCreateInfo({}, bindings));
    const vk::PushConstantRange range(vk::ShaderStageFlagBits::eCompute, 0, push_constant_bytes);
    const vk::DescriptorSetLayout set_layout = *p.set_layout;
    p.layout =
        vk::raii::PipelineLayout(d.device, vk::PipelineLayoutCreateInfo({}, set_layout, range));
    std::vector<vk::SpecializationMapEntry> entries;
    std::vector<std::uint32_t> values;
    for (const SpecConstant& c : constants) {
      entries.emplace_back(c.id, static_cast<std::uint32_t>(values.size() * 4), 4);
      values.push_back(c.value);
    }
    const vk::SpecializationInfo spec(static_cast<std::uint32_t>(entries.size()), entries.data(),
                                      values.size() * 4, values.data());
    const vk::PipelineShaderStageCreateInfo stage({}, vk::ShaderStageFlagBits::eCompute, *p.shader,
                                                  "main", &spec);
    p.pipeline =
        vk::raii::Pipeline(d.device, nullptr, vk::ComputePipelineCreateInfo({}, stage, *p.layout));
    return result;
  });
}

Bindings Device::create_bindings(const Pipeline& pipeline, std::span<const Buffer* const> buffers) {
  Impl& d = *impl_;
  const Pipeline::Impl& p = *pipeline.impl_;
  if (buffers.size() != p.buffer_count)
    throw Error(fmt::format("internal: {} buffers bound to a pipeline of {}", buffers.size(),
                            p.buffer_count));
  return guarded("binding buffers", [&] {
    Bindings result;
    result.impl_ = std::make_unique<Bindings::Impl>();
    Bindings::Impl& b = *result.impl_;
    const vk::DescriptorPoolSize size(vk::DescriptorType::eStorageBuffer, p.buffer_count);
    b.pool = vk::raii::DescriptorPool(
        d.device, vk::DescriptorPoolCreateInfo(vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet,
                                               1, size));
    const vk::DescriptorSetLayout set_layout = *p.set_layout;
    vk::raii::DescriptorSets sets(d.device, vk::DescriptorSetAllocateInfo(*b.pool, set_layout));
    b.set = std::move(sets[0]);
    std::vector<vk::DescriptorBufferInfo> infos;
    for (const Buffer* buffer : buffers)
      infos.emplace_back(*buffer->impl_->buffer, 0, VK_WHOLE_SIZE);
    std::vector<vk::WriteDescriptorSet> writes;
    for (std::uint32_t i = 0; i < p.buffer_count; ++i)
      writes.emplace_back(*b.set, i, 0, 1, vk::DescriptorType::eStorageBuffer, nullptr, &infos[i]);
    d.device.updateDescriptorSets(writes, nullptr);
    return result;
  });
}

Commands& Commands::fill(const Buffer& buffer, std::uint32_t value, std::uint64_t offset,
                         std::uint64_t bytes) {
  Step step;
  step.kind = Step::Kind::fill;
  step.buffer = &buffer;
  step.value = value;
  step.offset = offset;
  step.bytes = bytes;
  steps_.push_back(std::move(step));
  return *this;
}

Commands& Commands::dispatch(const Pipeline& pipeline, const Bindings& bindings,
                             const void* push_constants, std::uint32_t push_constant_bytes,
                             std::uint32_t groups_x, std::uint32_t groups_y) {
  Step step;
  step.kind = Step::Kind::dispatch;
  step.pipeline = &pipeline;
  step.bindings = &bindings;
  const auto* bytes = static_cast<const std::uint8_t*>(push_constants);
  step.push.assign(bytes, bytes + push_constant_bytes);
  step.groups_x = groups_x;
  step.groups_y = groups_y;
  steps_.push_back(std::move(step));
  return *this;
}

Commands& Commands::barrier() {
  Step step;
  step.kind = Step::Kind::barrier;
  steps_.push_back(std::move(step));
  return *this;
}

void Device::dispatch(const Pipeline& pipeline, const Bindings& bindings,
                      const void* push_constants, std::uint32_t push_constant_bytes,
                      std::uint32_t groups_x, std::uint32_t groups_y) {
  run(Commands().dispatch(pipeline, bindings, push_constants, push_constant_bytes, groups_x,
                          groups_y));
}

void Device::run(const Commands& list) {
  Impl& d = *impl_;
  for (const Commands::Step& step : list.steps_) {
    if (step.kind == Commands::Step::Kind::dispatch) {
      const Pipeline::Impl& p = *step.pipeline->impl_;
      if (step.push.size() != p.push_constant_bytes)
        throw Error(fmt::format("internal: {} push-constant bytes for a pipeline of {}",
                                step.push.size(), p.push_constant_bytes));
      if (step.groups_x > d.info.max_workgroup_count_x ||
          step.groups_y > d.info.max_workgroup_count_y)
        throw Error(fmt::format(
            "internal: dispatch of {} x {} workgroups exceeds the device's {} x {}", step.groups_x,
            step.groups_y, d.info.max_workgroup_count_x, d.info.max_workgroup_count_y));
    }
    if (step.kind == Commands::Step::Kind::fill) {
      const std::uint64_t size = step.buffer->impl_->bytes;
      const std::uint64_t bytes =
          step.bytes == Commands::kWholeBuffer ? size - std::min(size, step.offset) : step.bytes;
      if (step.offset % 4 != 0 || bytes % 4 != 0 || step.offset + bytes > size)
        throw Error(fmt::format("internal: fill of bytes {}..{} of a {}-byte buffer", step.offset,
                                step.offset + bytes, size));
    }
  }
  guarded("running a kernel", [&] {
    d.submit([&] {
      for (const Commands::Step& step : list.steps_) {
        switch (step.kind) {
          case Commands::Step::Kind::fill: {
            const std::uint64_t size = step.buffer->impl_->bytes;
            const std::uint64_t bytes =
                step.bytes == Commands::kWholeBuffer ? size - step.offset : step.bytes;
            if (bytes > 0)
              d.commands.fillBuffer(*step.buffer->impl_->buffer, step.offset, bytes, step.value);
            break;
          }
          case Commands::Step::Kind::barrier: {
            const vk::MemoryBarrier all(
                vk::AccessFlagBits::eShaderWrite | vk::AccessFlagBits::eTransferWrite,
                vk::AccessFlagBits::eShaderRead | vk::AccessFlagBits::eShaderWrite |
                    vk::AccessFlagBits::eTransferRead | vk::AccessFlagBits::eTransferWrite);
            const auto stages =
                vk::PipelineStageFlagBits::eComputeShader | vk::PipelineStageFlagBits::eTransfer;
            d.commands.pipelineBarrier(stages, stages, {}, all, {}, {});
            break;
          }
          case Commands::Step::Kind::dispatch: {
            const Pipeline::Impl& p = *step.pipeline->impl_;
            d.commands.bindPipeline(vk::PipelineBindPoint::eCompute, *p.pipeline);
            const vk::DescriptorSet set = *step.bindings->impl_->set;
            d.commands.bindDescriptorSets(vk::PipelineBindPoint::eCompute, *p.layout, 0, set, {});
            if (!step.push.empty())
              d.commands.pushConstants<std::uint8_t>(
                  *p.layout, vk::ShaderStageFlagBits::eCompute, 0,
                  vk::ArrayProxy<const std::uint8_t>(static_cast<std::uint32_t>(step.push.size()),
                                                     step.push.data()));
            d.commands.dispatch(step.groups_x, step.groups_y, 1);
            break;
          }
        }
      }
    });
  });
}

}  // namespace umbra::kernels::gpu
