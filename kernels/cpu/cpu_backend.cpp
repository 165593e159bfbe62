// The CPU (TBB) backend: the reference implementation of every kernel.
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "core/error.hpp"
#include "core/log.hpp"
#include "kernels/backend.hpp"
#include "kernels/cpu/footprint_rays.hpp"
#include "kernels/cpu/sem_march.hpp"
#include "kernels/cpu/sem_sweep.hpp"
#include "kernels/cpu/voxel_rays.hpp"
#include "kernels/sem_common.h"
#include "kernels/sem_elevation.hpp"
#include "kernels/sem_request.hpp"

namespace umbra::kernels {
namespace {

// A run of kGroupLanes targets side by side in one row (bulk mode lists targets row by row),
// or a single target.
struct WorkItem {
  std::size_t first;
  int lanes;
};

std::vector<WorkItem> plan_work(std::span<const CellIndex> targets) {
  std::vector<WorkItem> items;
  std::size_t i = 0;
  while (i < targets.size()) {
    bool run = i + cpu::kGroupLanes <= targets.size();
    for (int j = 1; run && j < cpu::kGroupLanes; ++j)
      run = targets[i + j] == CellIndex{targets[i].row, targets[i].col + j};
    const int lanes = run ? cpu::kGroupLanes : 1;
    items.push_back({i, lanes});
    i += static_cast<std::size_t>(lanes);
  }
  return items;
}

class CpuPlan final : public SemPlan {
 public:
  CpuPlan(const HeightGrid& grid, const SemSettings& settings)
      : SemPlan(grid, settings), rays(settings, grid) {
    // Bounding chunks of a ray pays only when rays are long: on shorter ones the vectorised march
    // of every checkpoint is faster (measured on the bundled DSMs: 234- and 400-cell rays march
    // 10-25 % faster in full, 1359-cell rays 35 % faster with the pyramid). Both give the same
    // values bit for bit, so this only chooses the faster route.
    if (settings.method == SemMethod::pyramid && rays.longest() >= settings.pyramid_min_ray)
      pyramid.emplace(grid.heights);
    if (settings.method == SemMethod::sweep) sweep_all_azimuths();
  }
  RayTable rays;
  std::optional<MaxPyramid> pyramid;
  // --method sweep: tan(mask) of every cell, azimuth-major (a * cells + row * width + col).
  std::unique_ptr<float[]> swept;

 private:
  void sweep_all_azimuths() {
    const SemSettings& s = settings();
    const std::size_t cells = static_cast<std::size_t>(grid().heights.cell_count());
    const std::size_t count = static_cast<std::size_t>(s.azimuth_count());
    constexpr double kMaxBytes = 8.0 * (1ull << 30);
    if (static_cast<double>(cells * count) * sizeof(float) > kMaxBytes)
      fail(
          "--method sweep holds every cell's mask in memory ({:.1f} GiB here, at most 8); use "
          "--method pyramid with --max-distance for tiles of bounded memory",
          static_cast<double>(cells * count) * sizeof(float) / (1ull << 30));
    if (grid().heights.row_stride != grid().heights.width)
      fail("internal: --method sweep needs a contiguous grid");
    swept.reset(new float[cells * count]);  // every value is written by the sweep
    tbb::parallel_for(std::size_t{0}, count, [&](std::size_t a) {
      cpu::sweep_azimuth(grid(), s.azimuth_deg(static_cast<int>(a)), s.observer_height_m,
                         swept.get() + a * cells);
    });
  }
};

class CpuSemKernel final : public SemKernel {
 public:
  std::unique_ptr<SemPlan> prepare(const HeightGrid& grid, const SemSettings& settings) override {
    settings.validate();
    return std::make_unique<CpuPlan>(grid, settings);
  }

  using SemKernel::run;
  void run(const SemPlan& base_plan, std::span<const CellIndex> targets,
           const SemOutput& output) override {
    const auto& plan = dynamic_cast<const CpuPlan&>(base_plan);
    const HeightGrid& grid = plan.grid();
    const SemSettings& settings = plan.settings();
    const RayTable& rays = plan.rays;
    const int azimuths = settings.azimuth_count();
    check_sem_request(grid, settings, targets, output);

    const MaxPyramid* pyramid_ptr = plan.pyramid ? &*plan.pyramid : nullptr;
    const std::vector<WorkItem> items = plan_work(targets);

    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, items.size(), 4),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t item = range.begin(); item != range.end(); ++item) {
            const std::size_t first = items[item].first;
            const int lanes = items[item].lanes;
            float h0[cpu::kGroupLanes];
            bool nodata[cpu::kGroupLanes];
            for (int j = 0; j < lanes; ++j) {
              const CellIndex t = targets[first + j];
              const float ground = grid.heights(t.row, t.col);
              nodata[j] = std::isnan(ground);
              h0[j] = nodata[j] ? std::numeric_limits<float>::infinity()
                                : umbra_observer_height(ground, settings.observer_height_m);
            }
            for (int a = 0; a < azimuths; ++a) {
              int end[cpu::kGroupLanes];
              float best[cpu::kGroupLanes];
              rays.first_outside_row(a, targets[first], lanes, end);
              std::fill(best, best + lanes, -std::numeric_limits<float>::infinity());
              if (plan.swept) {
                const std::size_t cells = static_cast<std::size_t>(grid.heights.cell_count());
                for (int j = 0; j < lanes; ++j) {
                  const CellIndex t = targets[first + j];
                  best[j] = plan.swept[a * cells + static_cast<std::size_t>(
                                                       t.row * grid.heights.width + t.col)];
                }
              } else if (lanes == cpu::kGroupLanes) {
                cpu::march_group(rays, a, grid, pyramid_ptr, targets[first], h0, end, best);
              } else {
                best[0] = pyramid_ptr != nullptr
                              ? cpu::march_pyramid(rays, a, grid, *pyramid_ptr, targets[first],
                                                   h0[0], 1, end[0], best[0])
                              : cpu::march_naive(rays, a, grid, targets[first], h0[0], 1, end[0],
                                                 best[0]);
              }
              for (int j = 0; j < lanes; ++j) {
                const std::size_t o = (first + j) * static_cast<std::size_t>(azimuths) + a;
                if (!output.edge_reached.empty())
                  output.edge_reached[o] = end[j] <= rays.length(a) ? 1 : 0;
                output.elevation_deg[o] = nodata[j] ? std::numeric_limits<float>::quiet_NaN()
                                                    : elevation_deg_from_tangent(best[j]);
                if (!output.nodata_cells.empty())
                  output.nodata_cells[o] =
                      cpu::count_nodata(rays, a, grid, targets[first + j], end[j]);
                if (!output.horizon_distance_m.empty()) {
                  const int k = nodata[j] || plan.swept
                                    ? 0
                                    : cpu::argmax_checkpoint(rays, a, grid, targets[first + j],
                                                             h0[j], end[j]);
                  output.horizon_distance_m[o] =
                      k > 0 ? static_cast<float>(1.0 / rays.inverse_distance(a)[k])
                            : std::numeric_limits<float>::quiet_NaN();
                }
              }
            }
          }
        });
  }
};

class CpuBackend final : public Backend {
 public:
  std::string name() const override { return "cpu"; }
  std::string device_name() const override {
    // The arena's concurrency ignores --threads (a tbb::global_control): report the smaller.
    const auto limit =
        tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
    const auto threads = std::min<std::size_t>(
        limit, static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()));
    return fmt::format("CPU, {} thread{} (TBB)", threads, threads == 1 ? "" : "s");
  }

 protected:
  void* implementation(KernelFamily family) override {
    return implementation_among(family, sem_, *voxel_rays_, *footprint_rays_);
  }

 private:
  CpuSemKernel sem_;
  std::unique_ptr<VoxelRayKernel> voxel_rays_ = make_cpu_voxel_ray_kernel();
  std::unique_ptr<FootprintRayKernel> footprint_rays_ = make_cpu_footprint_ray_kernel();
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend() { return std::make_unique<CpuBackend>(); }

}  // namespace umbra::kernels
