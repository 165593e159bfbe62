#include "raster/bulk_budget.hpp"

#include <gdal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "core/error.hpp"
#include "core/log.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::raster {

std::string format_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 6) {
    bytes /= 1024.0;
    ++u;
  }
  return fmt::format("{:.1f} {}", bytes, units[u]);
}

std::uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0
             ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page)
             : 0;
}

BulkBudget estimate_bulk_budget(const Georef& g, const kernels::SemSettings& settings,
                                const BulkOutputs& outputs, std::int64_t halo) {
  const double azimuths = settings.azimuth_count();
  const double tile =
      static_cast<double>(std::min<std::int64_t>(outputs.tile_size, std::max(g.width, g.height)));
  const double window_w = std::min(static_cast<double>(g.width), tile + 2.0 * halo);
  const double window_h = std::min(static_cast<double>(g.height), tile + 2.0 * halo);
  BulkBudget b;
  b.window_cells = static_cast<std::int64_t>(std::min(window_w * window_h, 9e18));
  // Heights as float, a max pyramid of a third more, the target-mask strip.
  const double window_bytes = window_w * window_h * 4.0 * (1.0 + 1.0 / 3.0);
  const double cube_value_bytes = outputs.cube ? (outputs.float_cube ? 4.0 : 1.0) : 0.0;
  double per_cell_out = cube_value_bytes * azimuths;
  for (const auto* p : {&outputs.svf, &outputs.vsf, &outputs.mean_mask, &outputs.open_sky})
    if (*p) per_cell_out += 4.0;
  if (outputs.visible) per_cell_out += 12.0;
  // Tiles in flight between the kernel and the asynchronous writer, and a batch of masks.
  const double tiles_in_flight = 4.0 * tile * tile * per_cell_out;
  const double batch = 8192.0 * azimuths * 4.0;
  ensure_gdal_registered();  // sets GDAL's block cache: 64 MiB unless GDAL_CACHEMAX says
  const double gdal_cache = static_cast<double>(GDALGetCacheMax64());
  // The program itself: umbra's code and its libraries (GDAL, OpenCV, TBB, Vulkan loader) are
  // about 60 MiB resident before any work (peak RSS of a run refused at its budget check).
  constexpr double kProgramBytes = 64.0 * (1 << 20);
  b.working_bytes = window_bytes + tiles_in_flight + batch + gdal_cache + kProgramBytes;
  if (settings.method == kernels::SemMethod::sweep) {  // the masks of one strip of rows
    const double rows = settings.sweep_strip_rows > 0
                            ? static_cast<double>(settings.sweep_strip_rows)
                            : static_cast<double>(g.height);
    b.working_bytes += rows * static_cast<double>(g.width) * azimuths * 4.0;
  }
  b.output_bytes = static_cast<double>(g.width) * static_cast<double>(g.height) * per_cell_out;
  return b;
}

namespace {

double budget_bytes(const BulkOutputs& outputs) {
  return outputs.memory_budget > 0 ? static_cast<double>(outputs.memory_budget)
                                   : 0.75 * static_cast<double>(physical_memory_bytes());
}

}  // namespace

kernels::SemSettings fit_sweep_to_budget(const Georef& g, kernels::SemSettings settings,
                                         const BulkOutputs& outputs, std::int64_t halo) {
  if (settings.method != kernels::SemMethod::sweep) return settings;
  const double memory = budget_bytes(outputs);
  if (memory <= 0) return settings;  // unknown machine: the rows asked (0: the whole grid)
  // A plan's tile (a region) sweeps its own rows only.
  const std::int64_t rows = outputs.region ? outputs.region->height : g.height;
  const std::int64_t most =
      settings.sweep_strip_rows > 0 ? std::min(settings.sweep_strip_rows, rows) : rows;
  settings.sweep_strip_rows = most;
  if (estimate_bulk_budget(g, settings, outputs, halo).working_bytes <= memory) return settings;
  settings.sweep_strip_rows = 1;
  const double fixed = estimate_bulk_budget(g, settings, outputs, halo).working_bytes;
  const double per_row = static_cast<double>(g.width) * settings.azimuth_count() * 4.0;
  const std::int64_t tile = std::max<std::int64_t>(1, outputs.tile_size);
  const double fit = std::floor((memory - fixed) / per_row);
  // Whole bulk tiles per strip, at least one: a tile's rows are swept together.
  settings.sweep_strip_rows =
      std::min(most, std::max<std::int64_t>(tile, static_cast<std::int64_t>(fit) / tile * tile));
  return settings;
}

void check_bulk_budget(const Georef& g, const kernels::SemSettings& settings,
                       const BulkOutputs& outputs, std::int64_t halo) {
  const BulkBudget b = estimate_bulk_budget(g, settings, outputs, halo);
  const double memory = budget_bytes(outputs);
  if (memory > 0 && b.working_bytes > memory) {
    const bool whole = !std::isfinite(settings.max_distance_m);
    if (settings.method == kernels::SemMethod::sweep)
      fail(
          "--method sweep needs about {} of working memory (the whole DSM and the masks of "
          "strips of {} rows), over the budget of {} (--memory): give more --memory or use "
          "--method pyramid",
          format_bytes(b.working_bytes), settings.sweep_strip_rows, format_bytes(memory));
    fail(
        "bulk SEM needs about {} of working memory (a DSM window of {} cells{}), over the budget "
        "of {} (--memory): {}",
        format_bytes(b.working_bytes), b.window_cells,
        whole ? ", the whole DSM, since --max-distance is unlimited" : "", format_bytes(memory),
        whole ? "give --max-distance (metres) to bound the window"
              : "lower --max-distance or --tile");
  }
  // Outputs by folder, against each folder's free space.
  std::map<std::string, double> per_folder;
  const double per_output_cells = static_cast<double>(g.width) * static_cast<double>(g.height);
  const double azimuths = settings.azimuth_count();
  const auto add = [&](const std::optional<std::filesystem::path>& p, double bytes_per_cell) {
    if (!p) return;
    std::filesystem::path dir = std::filesystem::absolute(*p).parent_path();
    per_folder[dir.string()] += per_output_cells * bytes_per_cell;
  };
  add(outputs.cube, (outputs.float_cube ? 4.0 : 1.0) * azimuths);
  for (const auto* p : {&outputs.svf, &outputs.vsf, &outputs.mean_mask, &outputs.open_sky})
    add(*p, 4.0);
  add(outputs.visible, 12.0);
  for (const auto& [dir, bytes] : per_folder) {
    std::error_code error;
    const auto space = std::filesystem::space(dir, error);
    if (error) continue;
    const double free = static_cast<double>(space.available);
    if (bytes / 4.0 > free)
      fail(
          "the outputs in {} need up to {} uncompressed (at least {} even at 4:1 compression), "
          "and it has {} free: use a coarser --azimuth-step, a --mask of the cells you need, or "
          "another folder",
          dir, format_bytes(bytes), format_bytes(bytes / 4.0), format_bytes(free));
    if (bytes > free)
      log::warn(
          "the outputs in {} need up to {} uncompressed and {} is free: they fit only if "
          "they compress",
          dir, format_bytes(bytes), format_bytes(free));
  }
}

}  // namespace umbra::raster
