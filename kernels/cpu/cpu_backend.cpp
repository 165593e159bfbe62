// The CPU (TBB) backend: the reference implementation of every kernel.
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <optional>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "kernels/backend.hpp"
#include "kernels/cpu/sem_march.hpp"

namespace umbra::kernels {
namespace {

class CpuBackend final : public Backend {
 public:
  std::string name() const override { return "cpu"; }
  std::string device_name() const override {
    return fmt::format("CPU, {} threads (TBB)", tbb::this_task_arena::max_concurrency());
  }

  void sem(const HeightGrid& grid, std::span<const CellIndex> targets,
           const SemSettings& settings, const SemOutput& output) override {
    settings.validate();
    const int azimuths = settings.azimuth_count();
    const std::size_t expected = targets.size() * static_cast<std::size_t>(azimuths);
    if (output.elevation_deg.size() != expected || output.edge_reached.size() != expected ||
        (!output.nodata_cells.empty() && output.nodata_cells.size() != expected))
      fail("internal: SEM output buffers hold {} values, {} needed", output.elevation_deg.size(),
           expected);
    for (const CellIndex& t : targets)
      if (!grid.heights.contains(t.row, t.col))
        fail("internal: SEM target ({}, {}) lies outside the {}x{} grid", t.row, t.col,
             grid.heights.width, grid.heights.height);

    const RayTable rays(settings, grid);
    std::optional<MaxPyramid> pyramid;
    if (settings.method == SemMethod::pyramid) pyramid.emplace(grid.heights);

    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, targets.size(), 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const CellIndex t = targets[i];
        const float ground = grid.heights(t.row, t.col);
        const double h0 = static_cast<double>(ground) + settings.observer_height_m;
        for (int a = 0; a < azimuths; ++a) {
          const std::size_t o = i * static_cast<std::size_t>(azimuths) + a;
          const int end = rays.first_outside(a, t);
          output.edge_reached[o] = end <= rays.length(a) ? 1 : 0;
          if (!output.nodata_cells.empty())
            output.nodata_cells[o] = cpu::count_nodata(rays, a, grid, t, end);
          if (std::isnan(ground)) {
            output.elevation_deg[o] = std::numeric_limits<float>::quiet_NaN();
            continue;
          }
          const double best = pyramid ? cpu::march_pyramid(rays, a, grid, *pyramid, t, h0, end)
                                      : cpu::march_naive(rays, a, grid, t, h0, end);
          output.elevation_deg[o] = static_cast<float>(rad_to_deg(std::atan(best)));
        }
      }
    });
  }
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend() { return std::make_unique<CpuBackend>(); }

std::unique_ptr<Backend> make_backend(std::string_view name) {
  if (name == "cpu") return make_cpu_backend();
  if (name == "auto") {
    log::info("--backend auto: this build has no Vulkan backend; using cpu");
    return make_cpu_backend();
  }
  if (name == "vulkan")
    fail("--backend {}: the Vulkan backend is not built yet in this version; use --backend cpu",
         name);
  fail("--backend '{}' is unknown (expected cpu)", name);
}

}  // namespace umbra::kernels
