// umbra devices: the Vulkan devices this machine has, with the limits that size the kernels.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "core/error.hpp"
#ifdef UMBRA_HAVE_VULKAN
#include "kernels/vulkan/gpu.hpp"
#endif

namespace umbra::cli {
namespace {

#ifdef UMBRA_HAVE_VULKAN
void run_devices(bool json) {
  const std::vector<kernels::gpu::DeviceInfo> devices = kernels::gpu::list_devices();
  const int preferred = kernels::gpu::preferred_device(devices);
  if (json) {
    nlohmann::json doc = nlohmann::json::array();
    for (const auto& d : devices)
      doc.push_back({{"index", d.index},
                     {"name", d.name},
                     {"type", d.type},
                     {"api_version", d.api_version},
                     {"driver", d.driver},
                     {"device_local_bytes", d.device_local_bytes},
                     {"max_workgroup_invocations", d.max_workgroup_invocations},
                     {"max_workgroup_count", {d.max_workgroup_count_x, d.max_workgroup_count_y}},
                     {"max_storage_buffer_range", d.max_storage_buffer_range},
                     {"max_storage_buffers_per_stage", d.max_storage_buffers_per_stage},
                     {"subgroup_size", d.subgroup_size},
                     {"default", d.index == preferred}});
    std::cout << doc.dump(2) << "\n";
    return;
  }
  if (devices.empty()) {
    std::cout << "no Vulkan device (for the CPU device: apt-get install mesa-vulkan-drivers)\n";
    return;
  }
  for (const auto& d : devices) {
    std::cout << fmt::format("{}{} {} ({}, Vulkan {})\n", d.index == preferred ? "*" : " ", d.index,
                             d.name, d.type, d.api_version);
    std::cout << fmt::format(
        "    driver {}\n    memory {:.1f} GiB device-local, largest buffer {:.1f} GiB\n"
        "    workgroups: {} invocations, {} x {} groups; subgroup {}; {} storage buffers\n",
        d.driver, d.device_local_bytes / 1073741824.0, d.max_storage_buffer_range / 1073741824.0,
        d.max_workgroup_invocations, d.max_workgroup_count_x, d.max_workgroup_count_y,
        d.subgroup_size, d.max_storage_buffers_per_stage);
  }
  std::cout << "* the device --backend vulkan uses unless --device names another\n";
}
#else
void run_devices(bool) {
  fail("devices: this build has no Vulkan backend; rebuild with -DUMBRA_VULKAN=ON");
}
#endif

}  // namespace

void add_devices_command(CLI::App& app, const GlobalOptions& global) {
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "devices",
      "List the Vulkan devices (index for --device, type, memory, limits); * marks the default.\n"
      "  umbra devices [--json]");
  cmd->add_flag("--json", *json, "Machine-readable output");
  cmd->callback([json, &global] {
    apply_global_options(global);
    run_devices(*json);
  });
}

}  // namespace umbra::cli
