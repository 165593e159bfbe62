#pragma once
// The kernel interface every backend implements. The CPU backend is the reference; a GPU
// backend must give the same answers (tests/test_sem_parity.cpp). Callers own the output buffers so
// that batches reuse them.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "core/grid_view.hpp"
#include "kernels/sem_settings.hpp"

namespace umbra::kernels {

// Output of the SEM kernel for T targets and A azimuths, target-major (index t * A + a).
struct SemOutput {
  std::span<float> elevation_deg;         // mask elevation; -90 when the ray has no checkpoint;
                                          // NaN when the target cell is nodata
  std::span<std::uint8_t> edge_reached;   // optional: 1 where the DSM edge came before the max
                                          // distance, so the mask is a lower bound of the true one
  std::span<std::uint32_t> nodata_cells;  // optional (empty: not counted): nodata checkpoints
                                          // within the max distance
  std::span<float> horizon_distance_m;    // optional: distance of the march checkpoint that sets
                                          // the mask (NaN when the ray has none, and with the
                                          // sweep, which does not track it)
};

// A grid made ready for SEM queries by one backend (ray tables, max pyramid; on a GPU the
// uploaded heights). The grid's heights must outlive it and stay unchanged.
class SemPlan {
 public:
  virtual ~SemPlan() = default;
  const HeightGrid& grid() const { return grid_; }
  const SemSettings& settings() const { return settings_; }

 protected:
  SemPlan(const HeightGrid& grid, const SemSettings& settings) : grid_(grid), settings_(settings) {}

 private:
  HeightGrid grid_;
  SemSettings settings_;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;         // "cpu", "vulkan"
  virtual std::string device_name() const = 0;  // what it runs on, for logs and benchmarks

  // Validates the settings (throws umbra::Error naming the flag) and prepares the grid.
  virtual std::unique_ptr<SemPlan> prepare_sem(const HeightGrid& grid,
                                               const SemSettings& settings) = 0;
  // Surface elevation mask of every target cell (grid coordinates) at every azimuth.
  virtual void sem(const SemPlan& plan, std::span<const CellIndex> targets,
                   const SemOutput& output) = 0;

  // Targets per sem() call that keep this backend busy without huge output buffers (bulk mode
  // and `umbra bench` batch by it). The CPU's 8192 keeps a batch's masks in cache.
  virtual std::size_t preferred_batch_targets(int /*azimuths*/) const { return 8192; }

  // prepare_sem + sem, for a single batch.
  void sem(const HeightGrid& grid, std::span<const CellIndex> targets, const SemSettings& settings,
           const SemOutput& output) {
    sem(*prepare_sem(grid, settings), targets, output);
  }
};

std::unique_ptr<Backend> make_cpu_backend();

// How a backend is chosen (the global flags --backend, --device, --gpu-memory).
struct BackendOptions {
  std::string name = "cpu";      // cpu, vulkan or auto
  int device = -1;               // Vulkan device index (`umbra devices`); -1: the preferred one
  std::uint64_t gpu_memory = 0;  // device memory budget in bytes; 0: 3/4 of the device's
};

// "cpu"; "vulkan" (throws umbra::Error in one line when Vulkan cannot run, or is not built);
// "auto": Vulkan on a GPU when one exists (named in the log), else the CPU, saying why, and the
// CPU again when the GPU later runs out of memory.
std::unique_ptr<Backend> make_backend(const BackendOptions& options);
std::unique_ptr<Backend> make_backend(std::string_view name);

// True when this build has the Vulkan backend (CMake option UMBRA_VULKAN).
bool vulkan_built();

}  // namespace umbra::kernels
