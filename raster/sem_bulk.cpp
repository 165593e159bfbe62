#include "raster/sem_bulk.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "raster/bulk_budget.hpp"
#include "raster/bulk_writers.hpp"
#include "raster/sem_batches.hpp"
#include "raster/sem_products.hpp"
#include "raster/tile_window.hpp"

namespace umbra::raster {
namespace {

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
  const std::int64_t halo = halo_cells(g.transform, settings.max_distance_m, whole);
  check_bulk_budget(g, fit_sweep_to_budget(g, settings, outputs, halo), outputs, halo);
}

// The GeoTIFF outputs of `umbra sem --all|--mask` as a consumer of the batch iteration: masks
// into tile buffers (quantised cube, derived rasters), tiles to the asynchronous writer.
class BulkOutputConsumer final : public SemBatchConsumer {
 public:
  BulkOutputConsumer(const BulkWriters& writers, AsyncTileWriter& async, const BulkOutputs& outputs,
                     const kernels::SemSettings& settings, BulkSummary& summary)
      : writers_(writers),
        async_(async),
        outputs_(outputs),
        settings_(settings),
        azimuths_(settings.azimuth_count()),
        summary_(summary) {}

  void begin_tile(const TileWindow& tw, std::size_t targets) override {
    buffers_ = async_.acquire();
    buffers_.row = tw.row - (outputs_.region ? outputs_.region->row : 0);
    buffers_.col = tw.col - (outputs_.region ? outputs_.region->col : 0);
    buffers_.width = tw.width;
    buffers_.height = tw.height;
    prepare_tile(buffers_, writers_, outputs_.float_cube, azimuths_,
                 targets != static_cast<std::size_t>(tw.width * tw.height));
  }

  void batch(const SemBatch& b) override {
    const auto start = std::chrono::steady_clock::now();
    tbb::parallel_for(std::size_t{0}, b.cells.size(), [&](std::size_t i) {
      const CellIndex cell = b.cells[i];
      fill_outputs(buffers_, static_cast<std::size_t>(cell.row * b.tile.width + cell.col),
                   b.elevation.subspan(i * static_cast<std::size_t>(azimuths_),
                                       static_cast<std::size_t>(azimuths_)),
                   writers_, outputs_, settings_.azimuth_step_deg);
    });
    summary_.products_seconds += seconds_since(start);
  }

  void end_tile(const TileWindow&) override {
    const auto start = std::chrono::steady_clock::now();
    async_.submit(std::move(buffers_));
    summary_.write_seconds += seconds_since(start);
  }

 private:
  const BulkWriters& writers_;
  AsyncTileWriter& async_;
  const BulkOutputs& outputs_;
  const kernels::SemSettings& settings_;
  int azimuths_;
  BulkSummary& summary_;
  TileBuffers buffers_;
};

BulkSummary run_bulk_sem(const RasterSource& dsm, const TargetMask& targets,
                         const kernels::SemSettings& asked, const BulkOutputs& outputs,
                         kernels::Backend& backend) {
  const kernels::SemSettings settings =
      fit_sweep_to_budget(dsm.georef(), asked, outputs,
                          halo_cells(dsm.georef().transform, asked.max_distance_m,
                                     std::max(dsm.georef().width, dsm.georef().height)));
  const std::int64_t rows_needed = outputs.region ? outputs.region->height : dsm.georef().height;
  if (settings.sweep_strip_rows > 0 && settings.sweep_strip_rows < rows_needed)
    log::info("--method sweep: strips of {} rows within the --memory budget",
              settings.sweep_strip_rows);
  check_bulk_plan(dsm, settings, outputs);
  // Refuses a DSM that is nodata everywhere before any output is created; a plan's tile (a
  // region) does not read the whole DSM: the plan refused that DSM when it was made.
  if (!outputs.region) dsm.min_max();
  BulkWriters writers(outputs.region ? region_georef(dsm.georef(), *outputs.region) : dsm.georef(),
                      settings, outputs);
  AsyncTileWriter async(writers);
  BulkSummary summary;
  BulkOutputConsumer consumer(writers, async, outputs, settings, summary);
  static_cast<SemIteration&>(summary) = for_each_sem_batch(
      dsm, targets, settings, outputs.tile_size, backend, consumer, outputs.region);
  if (!outputs.region && summary.targets == 0 && summary.nodata_targets == 0)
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
