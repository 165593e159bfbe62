#include "raster/sem_batches.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "core/error.hpp"
#include "core/progress.hpp"

namespace umbra::raster {

SemIteration for_each_sem_batch(const RasterSource& dsm, const TargetMask& targets,
                                const kernels::SemSettings& settings, std::int64_t tile,
                                kernels::Backend& backend, SemBatchConsumer& consumer,
                                std::optional<GridRegion> region) {
  const Georef& g = dsm.georef();
  const GridRegion area = region ? *region : whole_grid(g);
  if (area.row < 0 || area.col < 0 || area.width < 1 || area.height < 1 ||
      area.row + area.height > g.height || area.col + area.width > g.width)
    fail("internal: region {}x{} at ({}, {}) is not inside the {}x{} grid", area.width, area.height,
         area.row, area.col, g.width, g.height);
  const GeoTransform& t = g.transform;
  const int azimuths = settings.azimuth_count();
  const std::int64_t whole = std::max(g.width, g.height);
  const std::int64_t halo = halo_cells(t, settings.max_distance_m, whole);
  kernels::SemKernel& sem = backend.get<kernels::SemKernel>();

  const std::int64_t tiles_x = (area.width + tile - 1) / tile;
  const std::int64_t tiles_y = (area.height + tile - 1) / tile;
  // Rays that reach the whole DSM: one window and one plan serve every tile.
  const bool whole_window = halo >= whole;
  std::optional<Raster<float>> whole_dsm;
  std::unique_ptr<kernels::SemPlan> whole_plan;
  if (whole_window) {
    whole_dsm = dsm.read_all();
    whole_plan = sem.prepare({whole_dsm->view(), t.cell_width_m, t.cell_height_m}, settings);
  }

  // A multiple of 8 keeps the CPU backend's row groups of eight whole.
  const std::size_t batch_targets = (sem.preferred_batch_targets(azimuths) + 7) / 8 * 8;
  std::vector<CellIndex> cells;         // tile cells in tile coordinates
  std::vector<CellIndex> window_cells;  // the same in window coordinates
  std::vector<float> elevation;
  SemIteration summary;
  Progress progress("sem", static_cast<std::uint64_t>(area.width * area.height));

  for (std::int64_t ty = 0; ty < tiles_y; ++ty) {
    for (std::int64_t tx = 0; tx < tiles_x; ++tx) {
      const TileWindow tw =
          tile_window(g, area.row + ty * tile, area.col + tx * tile, tile, halo, area);
      const std::int64_t w = tw.width, h = tw.height;
      std::optional<Raster<float>> window_storage;
      if (!whole_window)
        window_storage =
            dsm.read_window(tw.window_row, tw.window_col, tw.window_width, tw.window_height);
      const Raster<float>& window = whole_window ? *whole_dsm : *window_storage;

      const std::vector<std::uint8_t> selected = targets.read(tw.row, tw.col, w, h);
      cells.clear();
      window_cells.clear();
      for (std::int64_t r = 0; r < h; ++r)
        for (std::int64_t c = 0; c < w; ++c) {
          if (selected[r * w + c] == 0) continue;
          const CellIndex in_window = tw.to_window(r, c);  // the whole DSM: the window starts at 0
          if (std::isnan(window.at(in_window.row, in_window.col))) {
            ++summary.nodata_targets;
            continue;
          }
          cells.push_back({r, c});
          window_cells.push_back(in_window);
        }
      consumer.begin_tile(tw, cells.size());
      std::unique_ptr<kernels::SemPlan> tile_plan;
      if (!whole_window && !cells.empty())
        tile_plan = sem.prepare({window.view(), t.cell_width_m, t.cell_height_m}, settings);
      const kernels::SemPlan* plan = whole_window ? whole_plan.get() : tile_plan.get();

      for (std::size_t first = 0; first < cells.size(); first += batch_targets) {
        const std::size_t count = std::min(batch_targets, cells.size() - first);
        const std::size_t n = count * static_cast<std::size_t>(azimuths);
        elevation.resize(n);
        const auto start = std::chrono::steady_clock::now();
        // No edge flags: they follow from the geometry (cube_masks_at recomputes them).
        sem.run(*plan, std::span<const CellIndex>(window_cells).subspan(first, count),
                {std::span<float>(elevation.data(), n), {}, {}, {}});
        summary.kernel_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        consumer.batch({tw, std::span<const CellIndex>(cells).subspan(first, count),
                        std::span<const float>(elevation.data(), n)});
      }
      consumer.end_tile(tw);
      summary.targets += cells.size();
      summary.cell_azimuths += cells.size() * static_cast<std::size_t>(azimuths);
      ++summary.tiles;
      progress.advance(static_cast<std::uint64_t>(w * h));
    }
  }
  progress.finish();
  return summary;
}

}  // namespace umbra::raster
