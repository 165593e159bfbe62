// The CPU (TBB) backend: the reference implementation of every kernel.
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <vector>

#include "core/error.hpp"
#include "core/log.hpp"
#include "kernels/backend.hpp"
#include "kernels/cpu/footprint_rays.hpp"
#include "kernels/cpu/sem_march.hpp"
#include "kernels/cpu/sem_sweep.hpp"
#include "kernels/cpu/voxel_rays.hpp"
#include "kernels/host_workers.hpp"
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
  }
  RayTable rays;
  std::optional<MaxPyramid> pyramid;

  // --method sweep: tan(mask) of the strip of rows holding `targets`, azimuth-major
  // (a * strip cells + (row - first row) * width + col), swept when the targets leave the strip
  // held. Bulk SEM asks for tiles row by row, so each strip is swept once.
  struct SweptStrip {
    std::int64_t row_begin = 0, row_end = 0;
    const float* data = nullptr;
    float at(int azimuth, CellIndex t, std::int64_t width) const {
      const auto cells = static_cast<std::size_t>((row_end - row_begin) * width);
      return data[static_cast<std::size_t>(azimuth) * cells +
                  static_cast<std::size_t>((t.row - row_begin) * width + t.col)];
    }
  };
  SweptStrip swept_strip_for(std::span<const CellIndex> targets) const {
    std::lock_guard lock(strip_mutex_);
    std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = -1;
    for (const CellIndex& t : targets) lo = std::min(lo, t.row), hi = std::max(hi, t.row);
    if (targets.empty() || (lo >= strip_begin_ && hi < strip_end_))
      return {strip_begin_, strip_end_, strip_.get()};
    const SemSettings& s = settings();
    const std::int64_t height = grid().heights.height, width = grid().heights.width;
    const std::int64_t rows = s.sweep_strip_rows > 0 ? s.sweep_strip_rows : height;
    const std::int64_t begin = lo;  // bulk tiles come row by row: strips start at a tile's row
    const std::int64_t end = std::min(height, std::max(begin + rows, hi + 1));
    const std::size_t cells = static_cast<std::size_t>((end - begin) * width);
    const std::size_t count = static_cast<std::size_t>(s.azimuth_count());
    constexpr double kMaxBytes = 8.0 * (1ull << 30);
    if (static_cast<double>(cells * count) * sizeof(float) > kMaxBytes)
      fail(
          "--method sweep holds the masks of {} rows at once ({:.1f} GiB here, at most 8); give "
          "--memory to sweep in strips, or use --method pyramid",
          end - begin, static_cast<double>(cells * count) * sizeof(float) / (1ull << 30));
    if (grid().heights.row_stride != width)
      fail("internal: --method sweep needs a contiguous grid");
    strip_.reset();                          // the old strip goes before the new one is allocated
    strip_.reset(new float[cells * count]);  // every value is written by the sweep
    tbb::parallel_for(std::size_t{0}, count, [&](std::size_t a) {
      cpu::sweep_azimuth(grid(), s.azimuth_deg(static_cast<int>(a)), s.observer_height_m, begin,
                         end, strip_.get() + a * cells);
    });
    strip_begin_ = begin, strip_end_ = end;
    return {begin, end, strip_.get()};
  }

 private:
  mutable std::mutex strip_mutex_;
  mutable std::unique_ptr<float[]> strip_;
  mutable std::int64_t strip_begin_ = 0, strip_end_ = 0;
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
    const bool swept = settings.method == SemMethod::sweep;
    const CpuPlan::SweptStrip strip = swept ? plan.swept_strip_for(targets) : CpuPlan::SweptStrip{};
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
              if (swept) {
                for (int j = 0; j < lanes; ++j)
                  best[j] = strip.at(a, targets[first + j], grid.heights.width);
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
                  const int k = nodata[j] || swept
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
    const std::size_t threads = host_worker_count();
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
