#pragma once
// The SEM kernel family: surface elevation masks of target cells. The CPU implementation is the
// reference; the Vulkan one gives the same answers (tests/test_sem_parity.cpp). Callers own the
// output buffers so that batches reuse them.
#include <cstdint>
#include <memory>
#include <span>

#include "core/grid_view.hpp"
#include "kernels/kernel_family.hpp"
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

// A grid made ready for SEM queries by one implementation (ray tables, max pyramid; on a GPU
// the uploaded heights). The grid's heights must outlive it and stay unchanged.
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

class SemKernel {
 public:
  static constexpr KernelFamily kFamily = KernelFamily::sem;
  virtual ~SemKernel() = default;

  // Validates the settings (throws umbra::Error naming the flag) and prepares the grid.
  virtual std::unique_ptr<SemPlan> prepare(const HeightGrid& grid, const SemSettings& settings) = 0;
  // Surface elevation mask of every target cell (grid coordinates) at every azimuth.
  virtual void run(const SemPlan& plan, std::span<const CellIndex> targets,
                   const SemOutput& output) = 0;
  // Targets per run() that keep this implementation busy without huge output buffers (bulk
  // mode and `umbra bench` batch by it). The CPU's 8192 keeps a batch's masks in cache.
  virtual std::size_t preferred_batch_targets(int /*azimuths*/) const { return 8192; }

  // prepare + run, for a single batch.
  void run(const HeightGrid& grid, std::span<const CellIndex> targets, const SemSettings& settings,
           const SemOutput& output) {
    run(*prepare(grid, settings), targets, output);
  }
};

}  // namespace umbra::kernels
