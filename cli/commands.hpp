#pragma once
// One registration function per subcommand; each file holds the flags of one verb and a run
// step that only translates them into one library call.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "kernels/backend.hpp"

namespace umbra::voxel {
class RankGroup;
}

namespace umbra::cli {

struct GlobalOptions {
  int threads = 0;  // 0: all cores
  std::string backend = "cpu";
  int device = -1;         // Vulkan device index; -1: the preferred one
  std::string gpu_memory;  // budget like 2G or 512M; empty: 3/4 of the device's memory
  bool quiet = false;
};

// The backend the global flags name (each kernel-running command calls it once).
std::unique_ptr<kernels::Backend> make_backend(const GlobalOptions& global);
// "512M", "2G", "1.5G", "4096" (MiB) -> bytes; throws umbra::Error naming the flag.
std::uint64_t parse_memory_size(const std::string& text, const char* flag);

// --threads, --backend, --device, --gpu-memory and --quiet (every program's).
void add_global_options(CLI::App& app, GlobalOptions& global);
// Applies the global flags; every subcommand calls it first (CLI11 runs subcommand callbacks
// before the parent's).
void apply_global_options(const GlobalOptions& global);

void add_sem_command(CLI::App& app, const GlobalOptions& global);
void add_convert_command(CLI::App& app, const GlobalOptions& global);
void add_info_command(CLI::App& app, const GlobalOptions& global);
void add_devices_command(CLI::App& app, const GlobalOptions& global);
void add_bench_command(CLI::App& app, const GlobalOptions& global);
void add_obs_command(CLI::App& app, const GlobalOptions& global);
void add_visibility_command(CLI::App& app, const GlobalOptions& global);
void add_skyplot_command(CLI::App& app, const GlobalOptions& global);
void add_simulate_command(CLI::App& app, const GlobalOptions& global);
void add_sampling_command(CLI::App& app, const GlobalOptions& global);
// With `group` (umbra-mpi), the map is split over the group's ranks (voxel/ranks.hpp).
void add_voxel_command(CLI::App& app, const GlobalOptions& global,
                       voxel::RankGroup* group = nullptr);
void add_heights_command(CLI::App& app, const GlobalOptions& global);
void add_context_command(CLI::App& app, const GlobalOptions& global);
void add_shadowmatch_command(CLI::App& app, const GlobalOptions& global);
void add_tiles_command(CLI::App& app, const GlobalOptions& global);
void add_roadside_command(CLI::App& app, const GlobalOptions& global);
void add_mosaic_command(CLI::App& app, const GlobalOptions& global);

}  // namespace umbra::cli
