// Chooses the backend named by --backend (and --device, --gpu-memory).
#include "core/error.hpp"
#include "core/log.hpp"
#include "kernels/backend.hpp"
#ifdef UMBRA_HAVE_VULKAN
#include "kernels/vulkan/vulkan_backend.hpp"
#endif

namespace umbra::kernels {

void Backend::missing(KernelFamily family) const {
  fail("the {} backend ({}) has no {} kernel", name(), device_name(), family_name(family));
}

bool vulkan_built() {
#ifdef UMBRA_HAVE_VULKAN
  return true;
#else
  return false;
#endif
}

std::unique_ptr<Backend> make_backend(std::string_view name) {
  BackendOptions options;
  options.name = std::string(name);
  return make_backend(options);
}

std::unique_ptr<Backend> make_backend(const BackendOptions& options) {
  const std::string& name = options.name;
  if (name == "cpu") return make_cpu_backend();
  if (name != "vulkan" && name != "auto")
    fail("--backend '{}' is unknown (expected cpu, vulkan or auto)", name);
#ifdef UMBRA_HAVE_VULKAN
  if (name == "vulkan") return make_vulkan_backend(options, nullptr);
  return make_auto_backend(options);
#else
  if (name == "auto") {
    log::info("--backend auto: this build has no Vulkan backend (UMBRA_VULKAN=OFF); using cpu");
    return make_cpu_backend();
  }
  fail(
      "--backend vulkan: this build has no Vulkan backend; rebuild with -DUMBRA_VULKAN=ON "
      "(needs libvulkan-dev and glslc) or use --backend cpu");
#endif
}

}  // namespace umbra::kernels
