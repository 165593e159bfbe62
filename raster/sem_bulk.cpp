#include "raster/sem_bulk.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "raster/bulk_budget.hpp"
#include "raster/bulk_writers.hpp"
#include "raster/sem_products.hpp"
#include "raster/tile_window.hpp"

namespace umbra::raster {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Fills one target's outputs from its mask.
void fill_outputs(TileBuffers& tile, std::size_t pixel, std::span<const float> mask,
                  const BulkWriters& writers, const BulkOutputs& outputs, double azimuth_step) {
  const bool float_cube = outputs.float_cube;
  const double cutoff_deg = outputs.open_sky_cutoff_deg;
  const std::size_t azimuths = mask.size();
  if (writers.has_cube() && float_cube)
    std::copy(mask.begin(), mask.end(), &tile.cube_f32[pixel * azimuths]);
  else if (writers.has_cube())
    for (std::size_t a = 0; a < azimuths; ++a)
      tile.cube_u8[pixel * azimuths + a] = quantise_mask(mask[a]);
  if (writers.has_derived(kSvf))
    tile.derived[kSvf][pixel] = static_cast<float>(sky_view_factor(mask));
  if (writers.has_derived(kVsf))
    tile.derived[kVsf][pixel] = static_cast<float>(visible_sky_fraction(mask));
  if (writers.has_derived(kMeanMask))
    tile.derived[kMeanMask][pixel] = static_cast<float>(mean_mask(mask));
  if (writers.has_derived(kOpenSky))
    tile.derived[kOpenSky][pixel] = static_cast<float>(open_sky_share(mask, cutoff_deg));
  if (writers.has_visible()) {
    const VisibleStats v = visible_satellite_stats(mask, azimuth_step, outputs.sky);
    tile.visible[3 * pixel] = v.mean_count;
    tile.visible[3 * pixel + 1] = std::isnan(v.mean_gdop) ? kFloatNodata : v.mean_gdop;
    tile.visible[3 * pixel + 2] = std::isnan(v.mean_pdop) ? kFloatNodata : v.mean_pdop;
  }
}

// Sizes a recycled tile's buffers; nodata where a cell is not a target (`partial`).
void prepare_tile(TileBuffers& tile, const BulkWriters& writers, bool float_cube, int azimuths,
                  bool partial) {
  const auto cells = static_cast<std::size_t>(tile.width * tile.height);
  if (writers.has_cube() && float_cube) {
    tile.cube_f32.resize(cells * azimuths);
    if (partial) std::fill(tile.cube_f32.begin(), tile.cube_f32.end(), kFloatNodata);
  } else if (writers.has_cube()) {
    tile.cube_u8.resize(cells * azimuths);
    if (partial) std::fill(tile.cube_u8.begin(), tile.cube_u8.end(), kCubeNodata);
  }
  for (int i = 0; i < 4; ++i)
    if (writers.has_derived(i)) tile.derived[i].assign(cells, kFloatNodata);
  if (writers.has_visible()) tile.visible.assign(3 * cells, kFloatNodata);
}

}  // namespace

void check_bulk_plan(const RasterSource& dsm, const kernels::SemSettings& settings,
                     const BulkOutputs& outputs) {
  settings.validate();
  if (outputs.tile_size < 16 || outputs.tile_size > 8192)
    fail("--tile {} is outside 16 .. 8192 cells", outputs.tile_size);
  const Georef& g = dsm.georef();
  const std::int64_t whole = std::max(g.width, g.height);
  check_bulk_budget(g, settings, outputs, halo_cells(g.transform, settings.max_distance_m, whole));
}

BulkSummary run_bulk_sem(const RasterSource& dsm, const TargetMask& targets,
                         const kernels::SemSettings& settings, const BulkOutputs& outputs,
                         kernels::Backend& backend) {
  check_bulk_plan(dsm, settings, outputs);
  const Georef& g = dsm.georef();
  const int azimuths = settings.azimuth_count();
  const GeoTransform& t = g.transform;
  const std::int64_t whole = std::max(g.width, g.height);
  const std::int64_t halo = halo_cells(t, settings.max_distance_m, whole);
  dsm.min_max();  // refuses a DSM that is nodata everywhere before any output is created

  kernels::SemKernel& sem = backend.get<kernels::SemKernel>();
  BulkWriters writers(g, settings, outputs);
  AsyncTileWriter async(writers);

  const std::int64_t tile = outputs.tile_size;
  const std::int64_t tiles_x = (g.width + tile - 1) / tile;
  const std::int64_t tiles_y = (g.height + tile - 1) / tile;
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
  BulkSummary summary;
  Progress progress("sem", static_cast<std::uint64_t>(g.width * g.height));

  for (std::int64_t ty = 0; ty < tiles_y; ++ty) {
    for (std::int64_t tx = 0; tx < tiles_x; ++tx) {
      const TileWindow tw = tile_window(g, ty * tile, tx * tile, tile, halo);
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
      TileBuffers buffers = async.acquire();
      buffers.row = tw.row;
      buffers.col = tw.col;
      buffers.width = w;
      buffers.height = h;
      prepare_tile(buffers, writers, outputs.float_cube, azimuths,
                   cells.size() != static_cast<std::size_t>(w * h));
      std::unique_ptr<kernels::SemPlan> tile_plan;
      if (!whole_window && !cells.empty())
        tile_plan = sem.prepare({window.view(), t.cell_width_m, t.cell_height_m}, settings);
      const kernels::SemPlan* plan = whole_window ? whole_plan.get() : tile_plan.get();

      for (std::size_t first = 0; first < cells.size(); first += batch_targets) {
        const std::size_t count = std::min(batch_targets, cells.size() - first);
        const std::size_t n = count * static_cast<std::size_t>(azimuths);
        elevation.resize(n);
        const auto start = std::chrono::steady_clock::now();
        // No edge flags: the cube does not store them (they follow from the geometry).
        sem.run(*plan, std::span<const CellIndex>(window_cells).subspan(first, count),
                {std::span<float>(elevation.data(), n), {}, {}, {}});
        summary.seconds += seconds_since(start);
        const auto products_start = std::chrono::steady_clock::now();
        tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) {
          const CellIndex cell = cells[first + i];
          fill_outputs(buffers, static_cast<std::size_t>(cell.row * w + cell.col),
                       std::span<const float>(&elevation[i * azimuths], azimuths), writers, outputs,
                       settings.azimuth_step_deg);
        });
        summary.products_seconds += seconds_since(products_start);
      }
      summary.targets += cells.size();
      summary.cell_azimuths += cells.size() * static_cast<std::size_t>(azimuths);
      ++summary.tiles;
      const auto submit_start = std::chrono::steady_clock::now();
      async.submit(std::move(buffers));
      summary.write_seconds += seconds_since(submit_start);
      progress.advance(static_cast<std::uint64_t>(w * h));
    }
  }
  progress.finish();
  if (summary.targets == 0 && summary.nodata_targets == 0)
    fail(
        "--mask: 0 target cells ({}): the mask selects no cell of the DSM (does it overlap the "
        "DSM, in the same CRS?)",
        targets.describe());
  const auto finish_start = std::chrono::steady_clock::now();
  async.finish();
  writers.commit();
  summary.write_seconds += seconds_since(finish_start);
  return summary;
}

}  // namespace umbra::raster
