#include "raster/sem_bulk.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "raster/sem_products.hpp"

namespace umbra::raster {
namespace {

std::string number_text(double value) {
  return std::isfinite(value) ? fmt::format("{:g}", value) : "inf";
}

constexpr std::size_t kBatchTargets = 8192;

struct DerivedWriter {
  std::unique_ptr<GeoTiffWriter> writer;
  std::vector<float> tile;
};

}  // namespace

BulkSummary run_bulk_sem(const RasterSource& dsm, const TargetMask& targets,
                         const kernels::SemSettings& settings, const BulkOutputs& outputs,
                         kernels::Backend& backend) {
  settings.validate();
  if (outputs.tile_size < 16) fail("--tile {} is too small (at least 16 cells)", outputs.tile_size);
  const Georef& g = dsm.georef();
  const int azimuths = settings.azimuth_count();
  const GeoTransform& t = g.transform;
  const std::int64_t whole = std::max(g.width, g.height);
  const std::int64_t halo =
      std::isfinite(settings.max_distance_m)
          ? std::min<std::int64_t>(
                whole, static_cast<std::int64_t>(std::ceil(
                           settings.max_distance_m / std::min(t.cell_width_m, t.cell_height_m))) +
                           1)
          : whole;
  dsm.min_max();  // refuses a DSM that is nodata everywhere before any output is created

  std::unique_ptr<GeoTiffWriter> cube;
  if (outputs.cube) {
    cube = std::make_unique<GeoTiffWriter>(
        *outputs.cube, g, azimuths, outputs.float_cube ? PixelType::float32 : PixelType::uint8,
        outputs.float_cube ? static_cast<double>(kFloatNodata) : kCubeNodata,
        outputs.compression);
    cube->set_metadata(kMetaAzimuthStep, fmt::format("{:g}", settings.azimuth_step_deg));
    cube->set_metadata(kMetaEncoding, outputs.float_cube ? kEncodingFloat : kEncodingUint8);
    cube->set_metadata(kMetaMaxDistance, number_text(settings.max_distance_m));
    cube->set_metadata(kMetaObserverHeight, fmt::format("{:g}", settings.observer_height_m));
    cube->set_metadata(kMetaMethod, std::string(kernels::to_string(settings.method)));
    for (int a = 0; a < azimuths; ++a)
      cube->set_band_description(a + 1, fmt::format("azimuth {:g} deg", settings.azimuth_deg(a)));
  }
  DerivedWriter svf, vsf, mean, open;
  auto make = [&](DerivedWriter& w, const std::optional<std::filesystem::path>& path,
                  const std::string& description) {
    if (!path) return;
    w.writer = std::make_unique<GeoTiffWriter>(*path, g, 1, PixelType::float32,
                                               static_cast<double>(kFloatNodata),
                                               outputs.compression);
    w.writer->set_band_description(1, description);
    w.writer->set_metadata(kMetaAzimuthStep, fmt::format("{:g}", settings.azimuth_step_deg));
    w.writer->set_metadata(kMetaMaxDistance, number_text(settings.max_distance_m));
    w.writer->set_metadata(kMetaObserverHeight, fmt::format("{:g}", settings.observer_height_m));
  };
  make(svf, outputs.svf, "sky-view factor 1 - mean sin^2(max(EL,0))");
  make(vsf, outputs.vsf, "visible-sky fraction 1 - mean sin(max(EL,0))");
  make(mean, outputs.mean_mask, "mean elevation mask (deg)");
  make(open, outputs.open_sky,
       fmt::format("share of azimuths with mask below {:g} deg", outputs.open_sky_cutoff_deg));
  if (!cube && !svf.writer && !vsf.writer && !mean.writer && !open.writer)
    fail("bulk SEM has no output: give -o CUBE.tif and/or --svf, --vsf, --mean-mask, --open-sky");

  const std::int64_t tile = outputs.tile_size;
  const std::int64_t tiles_x = (g.width + tile - 1) / tile;
  const std::int64_t tiles_y = (g.height + tile - 1) / tile;
  const bool whole_window = halo >= whole;
  std::optional<Raster<float>> whole_dsm;
  std::unique_ptr<kernels::SemPlan> whole_plan;
  if (whole_window) {
    whole_dsm = dsm.read_all();
    whole_plan = backend.prepare_sem({whole_dsm->view(), t.cell_width_m, t.cell_height_m}, settings);
  }

  std::vector<CellIndex> cells;         // tile cells in tile coordinates
  std::vector<CellIndex> window_cells;  // the same in window coordinates
  std::vector<float> elevation;
  std::vector<std::uint8_t> edge;
  std::vector<std::uint8_t> cube_u8;
  std::vector<float> cube_f32;
  BulkSummary summary;
  Progress progress("sem", static_cast<std::uint64_t>(g.width * g.height));

  for (std::int64_t ty = 0; ty < tiles_y; ++ty) {
    for (std::int64_t tx = 0; tx < tiles_x; ++tx) {
      const std::int64_t row = ty * tile, col = tx * tile;
      const std::int64_t h = std::min(tile, g.height - row), w = std::min(tile, g.width - col);
      const std::int64_t wr0 = std::max<std::int64_t>(0, row - halo);
      const std::int64_t wc0 = std::max<std::int64_t>(0, col - halo);
      const std::int64_t wr1 = std::min(g.height, row + h + halo);
      const std::int64_t wc1 = std::min(g.width, col + w + halo);
      std::optional<Raster<float>> window_storage;
      if (!whole_window) window_storage = dsm.read_window(wr0, wc0, wc1 - wc0, wr1 - wr0);
      const Raster<float>& window = whole_window ? *whole_dsm : *window_storage;

      const std::vector<std::uint8_t> selected = targets.read(row, col, w, h);
      cells.clear();
      window_cells.clear();
      std::uint64_t nodata_targets = 0;
      for (std::int64_t r = 0; r < h; ++r)
        for (std::int64_t c = 0; c < w; ++c) {
          if (selected[r * w + c] == 0) continue;
          if (std::isnan(window.at(row + r - wr0, col + c - wc0))) { ++nodata_targets; continue; }
          cells.push_back({r, c});
          window_cells.push_back({row + r - wr0, col + c - wc0});
        }
      const std::size_t tile_cells = static_cast<std::size_t>(w * h);
      const bool partial = cells.size() != tile_cells;  // then non-targets are nodata
      if (cube) {
        if (outputs.float_cube) cube_f32.resize(tile_cells * azimuths);
        else cube_u8.resize(tile_cells * azimuths);
        if (partial && outputs.float_cube) std::fill(cube_f32.begin(), cube_f32.end(), kFloatNodata);
        if (partial && !outputs.float_cube) std::fill(cube_u8.begin(), cube_u8.end(), kCubeNodata);
      }
      for (DerivedWriter* d : {&svf, &vsf, &mean, &open})
        if (d->writer) d->tile.assign(tile_cells, kFloatNodata);
      std::unique_ptr<kernels::SemPlan> tile_plan;
      if (!whole_window && !cells.empty())
        tile_plan = backend.prepare_sem({window.view(), t.cell_width_m, t.cell_height_m}, settings);
      const kernels::SemPlan* plan = whole_window ? whole_plan.get() : tile_plan.get();

      // Batches keep the float masks small and in cache; they end on a multiple of 8 so that
      // the backend's row groups stay whole.
      for (std::size_t first = 0; first < cells.size(); first += kBatchTargets) {
        const std::size_t count = std::min(kBatchTargets, cells.size() - first);
        const std::size_t n = count * static_cast<std::size_t>(azimuths);
        elevation.resize(n);
        edge.resize(n);
        const auto start = std::chrono::steady_clock::now();
        backend.sem(*plan, std::span<const CellIndex>(window_cells).subspan(first, count),
                    {std::span<float>(elevation.data(), n), std::span<std::uint8_t>(edge.data(), n),
                     {}, {}});
        const auto products_start = std::chrono::steady_clock::now();
        summary.seconds += std::chrono::duration<double>(products_start - start).count();
        tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) {
          const CellIndex cell = cells[first + i];
          const std::size_t pixel = static_cast<std::size_t>(cell.row * w + cell.col);
          const std::span<const float> mask(&elevation[i * azimuths], azimuths);
          if (cube && outputs.float_cube)
            std::copy(mask.begin(), mask.end(), &cube_f32[pixel * azimuths]);
          else if (cube)
            for (int a = 0; a < azimuths; ++a) cube_u8[pixel * azimuths + a] = quantise_mask(mask[a]);
          if (svf.writer) svf.tile[pixel] = static_cast<float>(sky_view_factor(mask));
          if (vsf.writer) vsf.tile[pixel] = static_cast<float>(visible_sky_fraction(mask));
          if (mean.writer) mean.tile[pixel] = static_cast<float>(mean_mask(mask));
          if (open.writer)
            open.tile[pixel] = static_cast<float>(open_sky_share(mask, outputs.open_sky_cutoff_deg));
        });
        summary.products_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - products_start).count();
      }
      summary.targets += cells.size();
      summary.nodata_targets += nodata_targets;
      summary.cell_azimuths += cells.size() * static_cast<std::size_t>(azimuths);
      ++summary.tiles;

      const auto write_start = std::chrono::steady_clock::now();
      if (cube)
        cube->write_window(row, col, w, h,
                           outputs.float_cube ? static_cast<const void*>(cube_f32.data())
                                              : static_cast<const void*>(cube_u8.data()));
      for (DerivedWriter* d : {&svf, &vsf, &mean, &open})
        if (d->writer) d->writer->write_window(row, col, w, h, d->tile.data());
      summary.write_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count();
      progress.advance(tile_cells);
    }
  }
  progress.finish();
  const auto commit_start = std::chrono::steady_clock::now();
  if (cube) cube->commit();
  for (DerivedWriter* d : {&svf, &vsf, &mean, &open})
    if (d->writer) d->writer->commit();
  summary.write_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - commit_start).count();
  return summary;
}

}  // namespace umbra::raster
