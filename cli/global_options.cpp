#include <tbb/global_control.h>

#include <cctype>
#include <cmath>
#include <memory>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/log.hpp"

namespace umbra::cli {

void add_global_options(CLI::App& app, GlobalOptions& global) {
  app.add_option("--threads", global.threads, "Worker threads for the CPU backend (0: all cores)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--backend", global.backend,
                 "Compute backend: cpu (TBB), vulkan (GPU; fails if it cannot run), or auto "
                 "(vulkan on a GPU when there is one, else cpu)")
      ->check(CLI::IsMember({"cpu", "vulkan", "auto"}))
      ->capture_default_str();
  app.add_option("--device", global.device,
                 "Vulkan device index from `umbra devices` (default: first discrete GPU, else "
                 "integrated, else the CPU device)")
      ->check(CLI::Range(0, 64));
  app.add_option("--gpu-memory", global.gpu_memory,
                 "Device memory budget of the Vulkan backend, e.g. 2G or 512M (default: 3/4 of "
                 "the device's memory); larger work runs in batches");
  app.add_flag("-q,--quiet", global.quiet, "No progress bar or informational messages");
}

void apply_global_options(const GlobalOptions& global) {
  static std::unique_ptr<tbb::global_control> threads;
  log::set_quiet(global.quiet);
  if (global.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<std::size_t>(global.threads));
}

std::uint64_t parse_memory_size(const std::string& text, const char* flag) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    fail("{} '{}' is not a size (examples: 512M, 2G, 4096 for MiB)", flag, text);
  }
  const std::string unit = text.substr(used);
  double scale = 1048576.0;  // a bare number is MiB
  if (unit == "K" || unit == "KiB")
    scale = 1024.0;
  else if (unit == "G" || unit == "GiB")
    scale = 1073741824.0;
  else if (unit == "T" || unit == "TiB")
    scale = 1099511627776.0;
  else if (!unit.empty() && unit != "M" && unit != "MiB")
    fail("{} '{}': unknown unit '{}' (K, M, G or T)", flag, text, unit);
  const double bytes = value * scale;
  if (!std::isfinite(bytes) || bytes < 16.0 * 1048576.0 || bytes > 1e15)
    fail("{} '{}' is not a plausible memory budget (16M .. 1000T)", flag, text);
  return static_cast<std::uint64_t>(bytes);
}

std::unique_ptr<kernels::Backend> make_backend(const GlobalOptions& global) {
  kernels::BackendOptions options;
  options.name = global.backend;
  options.device = global.device;
  if (!global.gpu_memory.empty())
    options.gpu_memory = parse_memory_size(global.gpu_memory, "--gpu-memory");
  return kernels::make_backend(options);
}

}  // namespace umbra::cli
