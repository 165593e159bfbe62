// umbra sem: surface elevation masks at points, or in bulk over a DSM.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/orbit_loading.hpp"
#include "cli/sem_flags.hpp"
#include "cli/sem_plans.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/sky_table.hpp"
#include "raster/sem_bulk.hpp"
#include "raster/sem_points.hpp"
#include "raster/skyplot.hpp"
#include "raster/tile_window.hpp"

namespace umbra::cli {
namespace {

struct SemOptions {
  std::string dsm;
  std::vector<std::string> points;
  std::string points_file;
  bool all = false;
  std::string mask;
  std::string output;
  bool json = false;
  SemFlags sem;
  bool float_cube = false;
  std::string svf, vsf, mean_mask, open_sky, skyplot;
  double cutoff = 15.0;
  std::string compress = "deflate";
  std::int64_t tile = 128;
  std::string memory;
  // Tile plans (docs/scale.md)
  std::string plan;
  std::int64_t tiles = 0, tile_size = 0;
  // --visible-count
  std::string visible;
  std::vector<std::string> nav;
  std::string sp3, time, until;
  double every = 600.0;
  double sat_cutoff = 5.0;
};

// Satellite directions at the DSM's centre at every epoch of [--time, --until] (step --every).
raster::SkyEpochs sky_epochs(const SemOptions& o, const raster::RasterSource& dsm) {
  if (o.time.empty()) fail("--visible-count needs --time T (and optionally --until T2 --every S)");
  const gnss::GpsSeconds t0 = gnss::parse_gps_time(o.time, "--time");
  const gnss::GpsSeconds t1 = o.until.empty() ? t0 : gnss::parse_gps_time(o.until, "--until");
  if (t1 < t0) fail("--until {} is before --time {}", o.until, o.time);
  if (!(o.every >= 1.0)) fail("--every {} must be at least 1 s", o.every);
  if ((t1 - t0) / o.every > 100000)
    fail("--time .. --until holds more than 100000 epochs of --every");
  if (!(o.sat_cutoff >= 0 && o.sat_cutoff < 90))
    fail("--sat-cutoff {} is not an elevation", o.sat_cutoff);
  const auto orbits = load_orbits(o.nav, o.sp3, "sem --visible-count");
  const gnss::EcefToDsm frame(dsm);
  const auto& g = dsm.georef();
  const auto [lo, hi] = dsm.min_max();
  const gnss::Vec3 centre = frame.to_ecef(g.transform.col_centre_x(g.width / 2),
                                          g.transform.row_centre_y(g.height / 2), 0.5 * (lo + hi));
  const double convergence = gnss::dsm_grid_convergence_deg(dsm);  // masks are in grid azimuths
  // The sky at every epoch: nodes at the epochs themselves, so no direction is interpolated.
  const gnss::SkyTable table(*orbits, centre, t0, t1, o.every);
  raster::SkyEpochs sky;
  sky.cutoff_deg = o.sat_cutoff;
  std::vector<gnss::SkyDirection> directions;
  for (gnss::GpsSeconds t = t0; t <= t1 + 1e-6; t += o.every) {
    auto& epoch = sky.directions.emplace_back();
    table.directions_at(std::min(t, table.end()), 0.0, directions);
    for (const gnss::SkyDirection& d : directions)
      if (d.el_deg > 0) epoch.push_back({d.az_deg - convergence, d.el_deg});
    if (epoch.empty())
      fail(
          "--visible-count: the orbits cover no satellite at week {} tow {:.0f} (check --time "
          "against the navigation file's day)",
          gnss::gps_week(t), gnss::time_of_week(t));
  }
  log::info("visible count: {} epochs, {} satellites above the horizon at the first",
            sky.directions.size(), sky.directions.front().size());
  return sky;
}

std::optional<std::filesystem::path> optional_path(const std::string& s) {
  return s.empty() ? std::nullopt : std::optional<std::filesystem::path>(s);
}

std::vector<NamedPath> input_paths(const SemOptions& o) {
  std::vector<NamedPath> inputs{
      {"DSM", o.dsm}, {"--points", o.points_file}, {"--mask", o.mask}, {"--sp3", o.sp3}};
  for (const auto& nav : o.nav) inputs.push_back({"--nav", nav});
  return inputs;
}

// One skyplot per point: BASE_ID.png with the id made safe as a file name (no separators, no
// ".."), numbered _2, _3, ... where two ids give the same name.
std::vector<std::filesystem::path> skyplot_paths(const std::string& base,
                                                 const std::vector<raster::WorldPoint>& points) {
  std::vector<std::filesystem::path> paths;
  if (base.empty()) return paths;
  if (points.size() == 1) return {base};
  const std::filesystem::path p(base);
  std::set<std::string> used;
  for (const auto& point : points) {
    const std::string stem = p.stem().string() + "_" + safe_file_stem(point.id);
    std::string name = stem;
    for (int n = 2; !used.insert(name).second; ++n) name = fmt::format("{}_{}", stem, n);
    if (name != stem)
      log::info("--skyplot: point id '{}' is used twice; its plot is {}{}", point.id, name,
                p.extension().string());
    paths.push_back(p.parent_path() / (name + p.extension().string()));
  }
  return paths;
}

void run_point_mode(const SemOptions& o, const kernels::SemSettings& requested,
                    kernels::Backend& backend) {
  std::vector<raster::WorldPoint> points;
  for (std::size_t i = 0; i < o.points.size(); ++i) {
    raster::WorldPoint p = raster::parse_point(o.points[i]);
    p.id = std::to_string(i);
    points.push_back(p);
  }
  if (!o.points_file.empty())
    for (auto& p : raster::read_points_csv(o.points_file)) points.push_back(std::move(p));
  const auto skyplots = skyplot_paths(o.skyplot, points);
  std::vector<NamedPath> outputs{{"-o", o.output}};
  for (const auto& path : skyplots) outputs.push_back({"--skyplot", path.string()});
  check_outputs_distinct(input_paths(o), outputs);
  for (const auto& path : skyplots) check_seekable_output(path.string(), "--skyplot");
  const auto dsm = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
  if (dsm.band_count() != 1) log::warn("{}: {} bands; using band 1", o.dsm, dsm.band_count());
  const kernels::SemSettings settings = raster::clamp_max_distance(requested, dsm.georef());
  const auto masks = raster::sem_at_points(dsm, points, settings, backend);

  std::ostringstream text;
  if (o.json)
    raster::write_masks_json(text, masks, settings, o.dsm);
  else
    raster::write_masks_csv(text, masks, settings);
  // No -o is stdout, like -o - (which write_text_file handles with every other output).
  const std::string output = o.output.empty() ? "-" : o.output;
  write_text_file(output, [&](std::ostream& out) { out << text.str(); });
  if (output != "-")
    log::info("wrote {} ({} points x {} azimuths)", output, masks.size(), settings.azimuth_count());
  for (const auto& m : masks) {
    std::uint64_t nodata = 0;
    for (auto n : m.nodata_cells) nodata += n;
    if (nodata > 0)
      log::info("point {}: {} nodata cells crossed (they never block)", m.point.id, nodata);
  }
  for (std::size_t i = 0; i < skyplots.size(); ++i) {
    const auto& m = masks[i];
    const auto& path = skyplots[i];
    raster::write_skyplot_png(path, m.elevation_deg, settings.azimuth_step_deg,
                              {640, fmt::format("SEM at point {} ({:.1f}, {:.1f}), ground {:.1f} m",
                                                m.point.id, m.point.x, m.point.y, m.ground_m)});
    log::info("wrote {}", path.string());
  }
}

void run_bulk_mode(const SemOptions& o, const kernels::SemSettings& requested,
                   kernels::Backend& backend) {
  const std::vector<NamedPath> outputs_named{
      {"-o", o.output},           {"--svf", o.svf},
      {"--vsf", o.vsf},           {"--mean-mask", o.mean_mask},
      {"--open-sky", o.open_sky}, {"--visible-count", o.visible}};
  check_outputs_distinct(input_paths(o), outputs_named);
  for (const auto& out : outputs_named) check_seekable_output(out.path, out.flag);
  const auto dsm = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
  if (dsm.band_count() != 1) log::warn("{}: {} bands; using band 1", o.dsm, dsm.band_count());
  const kernels::SemSettings settings = raster::clamp_max_distance(requested, dsm.georef());
  const raster::TargetMask targets =
      o.all ? raster::TargetMask::all() : raster::TargetMask::open(o.mask, dsm.georef());
  raster::BulkOutputs outputs;
  outputs.cube = optional_path(o.output);
  outputs.float_cube = o.float_cube;
  outputs.svf = optional_path(o.svf);
  outputs.vsf = optional_path(o.vsf);
  outputs.mean_mask = optional_path(o.mean_mask);
  outputs.open_sky = optional_path(o.open_sky);
  outputs.open_sky_cutoff_deg = o.cutoff;
  outputs.compression = raster::parse_compression(o.compress);
  outputs.tile_size = o.tile;
  if (!o.memory.empty()) outputs.memory_budget = parse_memory_size(o.memory, "--memory");
  raster::check_bulk_plan(dsm, settings, outputs);
  if (!o.visible.empty()) {
    outputs.visible = o.visible;
    outputs.sky = sky_epochs(o, dsm);
  }
  const auto& g = dsm.georef();
  dsm.min_max();  // refuse an empty or unreadable DSM before the log line (run_bulk_sem reuses it)
  log::info(
      "bulk SEM of {} ({}x{} cells, {:g} m), targets: {}, {} azimuths, max distance {}, "
      "backend {}",
      o.dsm, g.width, g.height, g.transform.cell_width_m, targets.describe(),
      settings.azimuth_count(),
      std::isfinite(settings.max_distance_m) ? fmt::format("{:g} m", settings.max_distance_m)
                                             : std::string("to the DSM edge"),
      backend.device_name());
  const raster::BulkSummary s = raster::run_bulk_sem(dsm, targets, settings, outputs, backend);
  log::info(
      "{} target cells ({} on nodata, left as nodata), {:.3g} cell-azimuths in {:.2f} s "
      "({:.3g} per second)",
      s.targets, s.nodata_targets, static_cast<double>(s.cell_azimuths), s.kernel_seconds,
      s.kernel_seconds > 0 ? static_cast<double>(s.cell_azimuths) / s.kernel_seconds : 0.0);
  log::info(
      "time: kernel {:.2f} s, quantisation and derived rasters {:.2f} s, waiting for "
      "GeoTIFF writes {:.2f} s",
      s.kernel_seconds, s.products_seconds, s.write_seconds);
  for (const auto& path :
       {outputs.cube, outputs.svf, outputs.vsf, outputs.mean_mask, outputs.open_sky})
    if (path) log::info("wrote {}", path->string());
}

}  // namespace

void add_sem_command(CLI::App& app, const GlobalOptions& global) {
  auto options = std::make_shared<SemOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sem",
      "Surface elevation masks (seed 003): for each target cell and azimuth the highest "
      "elevation angle at which the DSM blocks the sky.\n"
      "Point mode:  umbra sem DSM.tif --point X,Y [--points P.csv] [-o MASK.csv | --json] "
      "[--skyplot SKY.png]\n"
      "Bulk mode:   umbra sem DSM.tif --all | --mask MASK [-o CUBE.tif] [--svf SVF.tif] ...");
  SemOptions& o = *options;
  cmd->add_option("dsm", o.dsm,
                  "DSM raster (any single-band raster GDAL reads; projected CRS "
                  "in metres, north-up); not with --plan PLAN --tile K, which reads the plan's");
  auto* point =
      cmd->add_option("--point", o.points, "Target point X,Y in the DSM's CRS (repeatable)");
  auto* points = cmd->add_option("--points", o.points_file,
                                 "CSV of target points with columns x,y (and optionally id)");
  auto* all = cmd->add_flag("--all", o.all, "Bulk: every DSM cell");
  auto* mask = cmd->add_option("--mask", o.mask,
                               "Bulk: cells of a mask raster on the DSM grid (non-zero = target) "
                               "or of any OGR layer (polygons: cells whose centre is inside; "
                               "lines: cells they touch)");
  all->excludes(mask)->excludes(point)->excludes(points);
  mask->excludes(point)->excludes(points);
  cmd->add_option("-o,--output", o.output,
                  "Point mode: CSV (point,x,y,azimuth_deg,elevation_deg,edge_reached; default "
                  "stdout). Bulk: the SEM cube GeoTIFF (one band per azimuth)");
  cmd->add_flag("--json", o.json,
                "Point mode: JSON instead of CSV (adds per azimuth nodata_cells and "
                "horizon_distance_m, the distance of the checkpoint that sets the mask)");
  add_sem_flags(cmd, o.sem);
  cmd->add_flag("--float", o.float_cube,
                "Bulk: float32 degrees in the cube (default uint8, 0.5 deg steps rounded up, "
                "negative angles as 0)");
  cmd->add_option("--svf", o.svf, "Bulk: sky-view factor raster, 1 - mean sin^2(max(EL,0))");
  cmd->add_option("--vsf", o.vsf, "Bulk: visible-sky fraction raster, 1 - mean sin(max(EL,0))");
  cmd->add_option("--mean-mask", o.mean_mask, "Bulk: mean mask elevation raster (degrees)");
  cmd->add_option("--open-sky", o.open_sky, "Bulk: share of azimuths whose mask is below --cutoff");
  cmd->add_option("--cutoff", o.cutoff, "Cut-off elevation for --open-sky in degrees")
      ->capture_default_str()
      ->check(finite_in(-90, 90, "deg"));
  cmd->add_option("--skyplot", o.skyplot,
                  "Point mode: skyplot PNG (one per point, suffixed _ID, when several)");
  cmd->add_option("--compress", o.compress, "GeoTIFF compression: deflate or zstd")
      ->check(CLI::IsMember({"deflate", "zstd"}))
      ->capture_default_str();
  auto* tile = cmd->add_option("--tile", o.tile,
                               "Bulk: tile size in cells (16 .. 8192). With --plan PLAN and no "
                               "DSM: the plan's tile to compute, 0-based")
                   ->capture_default_str();
  cmd->add_option("--plan", o.plan,
                  "Tile plan (docs/scale.md). With a DSM, --all/--mask and --tiles N or "
                  "--tile-size CELLS: write the plan (the cube and the derived rasters named; "
                  "their paths are ignored, umbra mosaic writes them). Without a DSM, with "
                  "--tile K [-o DIR/]: compute tile K into DIR (default PLAN_STEM.tiles/); a "
                  "complete tile is skipped");
  cmd->add_option("--tiles", o.tiles, "--plan: about this many tiles")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1000000}));
  cmd->add_option("--tile-size", o.tile_size, "--plan: tiles of this many cells a side")
      ->check(CLI::Range(std::int64_t{16}, std::int64_t{1} << 30));
  cmd->add_option("--memory", o.memory,
                  "Bulk: working-memory budget, e.g. 4G (default: 3/4 of the physical memory); "
                  "a run that needs more is refused before it starts; --method sweep sweeps "
                  "strips of rows that fit it");
  cmd->add_option("--visible-count", o.visible,
                  "Bulk: 3-band raster of the mean number of satellites above the mask, and the "
                  "mean GDOP and PDOP of that set, over --time .. --until");
  cmd->add_option("--nav", o.nav, "--visible-count: RINEX navigation files");
  cmd->add_option("--sp3", o.sp3, "--visible-count: SP3 orbits instead of --nav");
  cmd->add_option("--time", o.time, "--visible-count: GPS time YYYY-MM-DDTHH:MM:SS or WEEK:TOW");
  cmd->add_option("--until", o.until, "--visible-count: end of the span (default: --time only)");
  cmd->add_option("--every", o.every, "--visible-count: seconds between epochs")
      ->capture_default_str()
      ->check(finite_in(1, 604800, "s"));
  cmd->add_option("--sat-cutoff", o.sat_cutoff,
                  "--visible-count: satellites below this elevation never count, degrees")
      ->capture_default_str()
      ->check(finite_in(0, 89.9, "deg"));
  cmd->callback([options, tile, &global] {
    apply_global_options(global);
    const SemOptions& opt = *options;
    if (!opt.plan.empty() && opt.dsm.empty()) {
      if (tile->count() == 0)
        fail("sem --plan {}: give the tile to compute with --tile K", opt.plan);
      auto backend = make_backend(global);
      run_plan_tile({opt.plan, opt.output, opt.memory, opt.tile}, *backend);
      return;
    }
    if (opt.dsm.empty()) fail("sem: DSM is required (or --plan PLAN --tile K)");
    const kernels::SemSettings settings = opt.sem.settings();
    const bool point_mode = !opt.points.empty() || !opt.points_file.empty();
    const bool bulk_mode = opt.all || !opt.mask.empty();
    if (point_mode == bulk_mode)
      fail("sem: choose targets: --point/--points (point mode) or --all/--mask (bulk mode)");
    if (point_mode && (opt.float_cube || !opt.svf.empty() || !opt.vsf.empty() ||
                       !opt.mean_mask.empty() || !opt.open_sky.empty() || !opt.visible.empty()))
      fail(
          "sem: --float, --svf, --vsf, --mean-mask, --open-sky and --visible-count are bulk-mode "
          "outputs; use them with --all or --mask");
    if (bulk_mode && (opt.json || !opt.skyplot.empty()))
      fail("sem: --json and --skyplot are point-mode outputs; use them with --point or --points");
    if (!opt.plan.empty()) {
      if (!bulk_mode) fail("sem --plan: a plan is of a bulk run; give --all or --mask");
      PlanRequest request{opt.dsm,  opt.plan,       opt.mask, opt.tiles,  opt.tile_size, opt.tile,
                          settings, opt.float_cube, {},       opt.cutoff, opt.compress,  {}};
      const std::pair<const char*, const std::string*> derived[] = {{"svf", &opt.svf},
                                                                    {"vsf", &opt.vsf},
                                                                    {"mean_mask", &opt.mean_mask},
                                                                    {"open_sky", &opt.open_sky}};
      for (const auto& [name, path] : derived)
        if (!path->empty()) request.derived.push_back(name);
      if (!opt.visible.empty())
        request.sky = sky_epochs(
            opt, raster::RasterSource::open(opt.dsm, raster::GridCheck::metric_north_up));
      write_plan(request);
      return;
    }
    auto backend = make_backend(global);
    if (point_mode)
      run_point_mode(opt, settings, *backend);
    else
      run_bulk_mode(opt, settings, *backend);
  });
}

}  // namespace umbra::cli
