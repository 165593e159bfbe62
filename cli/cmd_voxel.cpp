// umbra voxel: a 3D occupancy map from GNSS signals (or any rays), OctoMap-compatible.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/orbit_loading.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/smartloc.hpp"
#include "raster/gdal_io.hpp"
#include "voxel/octomap_io.hpp"
#include "voxel/sensor_fit.hpp"
#include "voxel/voxel_job.hpp"
#include "voxel/voxel_map_dir.hpp"

namespace umbra::cli {
namespace {

struct VoxelOptions {
  std::vector<std::string> observations, rays;
  std::string bounds, like, crs, origin = "0,0,0";
  double resolution = 1.0;
  std::string update = "noisy-or";
  bool soft = false;
  int passes = 3;
  double prior = 0.01;
  std::string config;
  bool print_config = false;
  int position_samples = 1;
  double position_sigma = 0.0, position_sigma_v = 0.0;
  std::uint64_t seed = 1;
  std::string update_map, output, height_raster, height_png, footprints, footprint_heights;
  std::string slice_png;
  double slice_northing = NAN;
  std::string memory, swap_dir, entropy;
  std::string order = "auto";
  bool json = false;
};

std::vector<double> numbers(const std::string& text, std::size_t count, const char* flag) {
  std::vector<double> v;
  for (const std::string& f : csv::split_line(text)) {
    const auto x = csv::to_number(f);
    if (!x) fail("{} '{}': '{}' is not a finite number", flag, text, f);
    v.push_back(*x);
  }
  if (v.size() != count) fail("{} '{}' must hold {} comma-separated numbers", flag, text, count);
  return v;
}

// The box, CRS and grid convergence from --bounds/--crs or from a --like DSM.
void choose_volume(const VoxelOptions& o, voxel::VoxelJob& job) {
  voxel::MapVolume& v = job.volume;
  v.resolution = o.resolution;
  if (!o.like.empty()) {
    const auto dsm = raster::RasterSource::open(o.like, raster::GridCheck::metric_north_up);
    const auto [lo, hi] = dsm.min_max();
    const raster::Georef& g = dsm.georef();
    v.bounds.min = {g.transform.origin_x,
                    g.transform.origin_y - g.height * g.transform.cell_height_m,
                    std::floor(lo) - 1.0};
    v.bounds.max = {g.transform.origin_x + g.width * g.transform.cell_width_m, g.transform.origin_y,
                    std::ceil(hi) + 5.0};
    v.crs_wkt = g.crs_wkt;
    if (!v.crs_wkt.empty()) job.convergence_deg = gnss::dsm_grid_convergence_deg(dsm);
  }
  if (!o.bounds.empty()) {
    const std::vector<double> b = numbers(o.bounds, 6, "--bounds");
    v.bounds.min = {b[0], b[1], b[2]};
    v.bounds.max = {b[3], b[4], b[5]};
  }
  if (o.bounds.empty() && o.like.empty())
    fail("voxel: give the map's box with --bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX or --like DSM.tif");
  if (!o.crs.empty()) v.crs_wkt = o.crs;
  if (o.origin == "auto") {
    v.centre_origin();
  } else {
    const std::vector<double> p = numbers(o.origin, 3, "--origin");
    v.origin = {p[0], p[1], p[2]};
  }
}

void run_voxel(const VoxelOptions& o, const GlobalOptions& global, voxel::RankGroup* group) {
  voxel::VoxelJob job;
  job.sensor = o.config.empty() ? voxel::SensorModel{} : voxel::read_sensor_model(o.config);
  if (o.print_config) {
    std::cout << voxel::sensor_model_json(job.sensor) << "\n";
    return;
  }
  if (o.observations.empty() && o.rays.empty())
    fail("voxel: give observation tables (OBS...) or --rays RAYS.csv");
  std::vector<NamedPath> inputs, outputs;
  for (const auto& p : o.observations) inputs.push_back({"OBS", p});
  for (const auto& p : o.rays) inputs.push_back({"--rays", p});
  inputs.push_back({"--like", o.like});
  inputs.push_back({"--update-map", o.update_map});
  inputs.push_back({"--footprints", o.footprints});
  inputs.push_back({"--config", o.config});
  outputs = {{"-o", o.output},
             {"--height-raster", o.height_raster},
             {"--height-png", o.height_png},
             {"--slice-png", o.slice_png},
             {"--entropy", o.entropy},
             {"--footprint-heights", o.footprint_heights}};
  check_outputs_distinct(inputs, outputs);
  if (o.output.empty() && o.height_raster.empty() && o.height_png.empty() && o.slice_png.empty() &&
      o.footprint_heights.empty() && o.entropy.empty() && !o.json)
    fail(
        "voxel: nothing to write: give -o MAP.bt|MAP.ot|MAP.uvx, --height-raster, --height-png, "
        "--footprint-heights or --json");
  const bool map_dir = !o.output.empty() && voxel::is_voxel_map_dir(o.output);
  if (!o.output.empty() && !voxel::is_octomap_path(o.output) && !map_dir)
    fail(
        "voxel: -o {}: the map is written as OctoMap .bt (occupied/free) or .ot (log-odds), or "
        "as umbra's tiled .uvx directory",
        o.output);
  if (!o.update_map.empty() && !voxel::is_octomap_path(o.update_map) &&
      !voxel::is_voxel_map_dir(o.update_map))
    fail("voxel: --update-map {}: an OctoMap .ot (or .bt) file or a .uvx map is expected",
         o.update_map);
  if (o.footprint_heights.empty() != o.footprints.empty())
    fail("voxel: --footprints and --footprint-heights go together");
  // A .uvx map is a directory, not a file GDAL or liboctomap seeks in.
  for (const auto& [flag, path] : outputs)
    if (!path.empty() && !(flag == "-o" && map_dir)) check_seekable_output(path, flag);
  if (!o.memory.empty()) job.memory_budget = parse_memory_size(o.memory, "--memory");
  job.swap_dir = o.swap_dir;

  choose_volume(o, job);
  for (const auto& p : o.observations) job.observations.emplace_back(p);
  for (const auto& p : o.rays) job.ray_files.emplace_back(p);
  job.update.rule =
      o.update == "octomap" ? voxel::UpdateRule::octomap : voxel::UpdateRule::noisy_or;
  job.update.soft = o.soft;
  job.update.passes = o.passes;
  job.update.prior_occupancy = o.prior;
  job.sampling.samples = o.position_samples;
  job.sampling.sigma_h_m = o.position_sigma;
  job.sampling.sigma_v_m = o.position_sigma_v;
  job.sampling.seed = o.seed;
  job.update_map = o.update_map;
  job.order = o.order == "tiles"  ? voxel::RayOrder::tiles
              : o.order == "rays" ? voxel::RayOrder::rays
                                  : voxel::RayOrder::automatic;
  job.map_output = o.output;
  job.height_raster = o.height_raster;
  job.height_png = o.height_png;
  job.slice_png = o.slice_png;
  job.entropy = o.entropy;
  if (!o.slice_png.empty()) {
    if (!std::isfinite(o.slice_northing))
      fail("voxel: --slice-png needs --slice-northing Y (the section's northing in the CRS)");
    job.slice_northing = o.slice_northing;
  }
  job.footprints = o.footprints;
  job.footprint_heights = o.footprint_heights;

  auto backend = make_backend(global);
  const voxel::VoxelSummary s = voxel::run_voxel_job(job, *backend, group);
  if (group != nullptr && group->rank() != 0) return;  // rank 0 wrote the outputs
  log::info(
      "voxel: {} rays ({} outside the box), {} voxel updates, {} voxels known, {} occupied, "
      "{:.2f} bytes per voxel, {:.1f} s",
      s.rays, s.rays_outside, s.update.voxel_updates, s.known_voxels, s.occupied_voxels,
      s.bytes_per_voxel, s.total_seconds);
  for (const auto& [flag, path] : outputs)
    if (!path.empty()) log::info("wrote {}", path);
  if (o.json) std::cout << s.json(job) << "\n";
}

struct FitOptions {
  std::string table, config, output, sp3;
  std::vector<std::string> nav;
  bool json = false;
};

// A labelled observation table, or a smartLoc raw export read with the orbits.
std::vector<voxel::LabelledSignal> labelled_signals(const FitOptions& o) {
  if (!gnss::is_smartloc_raw(o.table)) {
    if (!o.nav.empty() || !o.sp3.empty())
      fail("{}: --nav / --sp3 are for a smartLoc raw export; this table carries its elevations",
           o.table);
    return voxel::read_labelled_signals(o.table);
  }
  if (o.nav.empty() && o.sp3.empty())
    fail(
        "{}: a smartLoc raw export: give its orbits with --nav NAV (its elevations come from "
        "them at the ground truth)",
        o.table);
  const auto orbits = load_orbits(o.nav, o.sp3, "voxel fit-sensor");
  std::uint64_t left_out = 0;
  auto rows = voxel::read_smartloc_signals(o.table, *orbits, &left_out);
  log::info("{}: smartLoc raw export, {} signals with an NLOS flag, {} left out ('#' or no orbit)",
            o.table, rows.size(), left_out);
  return rows;
}

void run_fit_sensor(const FitOptions& o) {
  std::vector<NamedPath> inputs{{"TABLE", o.table}, {"--config", o.config}, {"--sp3", o.sp3}};
  for (const auto& nav : o.nav) inputs.push_back({"--nav", nav});
  const NamedPath outputs[] = {{"-o", o.output}};
  check_outputs_distinct(inputs, outputs);
  const voxel::SensorModel start =
      o.config.empty() ? voxel::SensorModel{} : voxel::read_sensor_model(o.config);
  const std::vector<voxel::LabelledSignal> rows = labelled_signals(o);
  const voxel::SensorFit fit = voxel::fit_sensor(rows, start);
  const voxel::ModelScore before = voxel::score(start, rows);
  const voxel::SensorModel& best =
      fit.mixture_score.accuracy() > fit.logistic_score.accuracy() ? fit.mixture : fit.logistic;
  if (!o.output.empty()) {
    write_text_file(o.output,
                    [&](std::ostream& out) { out << voxel::sensor_model_json(best) << "\n"; });
    log::info("wrote {} (the {} model, the more accurate here)", o.output,
              voxel::to_string(best.kind));
  }
  const auto score_json = [](const voxel::ModelScore& s) {
    return nlohmann::ordered_json{{"accuracy", s.accuracy()},
                                  {"los_as_los", s.los_as_los},
                                  {"los_as_blocked", s.los_as_blocked},
                                  {"blocked_as_los", s.blocked_as_los},
                                  {"blocked_as_blocked", s.blocked_as_blocked}};
  };
  if (o.json) {
    nlohmann::ordered_json doc;
    doc["rows"] = fit.rows;
    doc["received"] = fit.received;
    doc["los"] = fit.los;
    doc["starting_model"] = score_json(before);
    doc["logistic"] = nlohmann::ordered_json::parse(voxel::sensor_model_json(fit.logistic));
    doc["logistic_score"] = score_json(fit.logistic_score);
    doc["mixture"] = nlohmann::ordered_json::parse(voxel::sensor_model_json(fit.mixture));
    doc["mixture_score"] = score_json(fit.mixture_score);
    doc["curve"] = nlohmann::ordered_json::array();
    for (const auto& b : fit.bins)
      doc["curve"].push_back({{"excess_db", b.excess_db},
                              {"count", b.count},
                              {"empirical_p_los", b.empirical},
                              {"fitted_p_los", b.fitted}});
    std::cout << doc.dump(2) << "\n";
    return;
  }
  const voxel::SensorModel& l = fit.logistic;
  std::cout << fmt::format(
      "{}: {} labelled signals ({} received, {} LOS)\n"
      "logistic (4PL on the C/N0 excess over the LOS curve): upper {:.3f}, lower {:.3f}, slope "
      "{:.3f}/dB, midpoint {:+.2f} dB, P(LOS | missing) {:.3f}\n"
      "mixture: Rician K {:.1f} dB, blocked {:.1f} dB below the curve (sigma {:.1f} dB), P(missing "
      "| LOS) {:.3f}, P(missing | blocked) {:.3f}\n"
      "accuracy (LOS iff P(LOS) >= 0.5): starting model {:.3f}, logistic {:.3f}, mixture {:.3f}\n\n"
      "{:>10} {:>8} {:>10} {:>10}\n",
      o.table, fit.rows, fit.received, fit.los, l.logistic_upper, l.logistic_lower,
      l.logistic_slope_per_db, l.logistic_midpoint_db, l.missing_p_los, fit.mixture.rician_k_db,
      fit.mixture.blocked_loss_db, fit.mixture.blocked_sigma_db, fit.mixture.missing_given_los,
      fit.mixture.missing_given_blocked, before.accuracy(), fit.logistic_score.accuracy(),
      fit.mixture_score.accuracy(), "excess dB", "signals", "P(LOS)", "4PL");
  for (const auto& b : fit.bins)
    std::cout << fmt::format("{:>10.1f} {:>8} {:>10.3f} {:>10.3f}\n", b.excess_db, b.count,
                             b.empirical, b.fitted);
}

}  // namespace

void add_voxel_command(CLI::App& app, const GlobalOptions& global, voxel::RankGroup* group) {
  auto o = std::make_shared<VoxelOptions>();
  CLI::App* cmd = app.add_subcommand(
      "voxel",
      "A 3D occupancy map from GNSS signals: each observation is a ray from the receiver towards\n"
      "the satellite, clipped to the box; a strong signal says the ray is free, a weak or missing\n"
      "one that some voxel on it is occupied (docs/voxel.md). Update rules: noisy-or (the exact\n"
      "marginal of 'blocked iff a voxel on the ray is occupied', online over batches) or octomap "
      "(OctoMap's\n"
      "hit/miss along the ray, bit-identical to liboctomap on free rays). Voxel keys are\n"
      "OctoMap's: floor((x - origin) / resolution) + 32768.\n"
      "  umbra simulate dsm.tif --nav brdc.n --random 20000 --box XMIN,YMIN,XMAX,YMAX --street "
      "dtm.tif \\\n"
      "      --time 2021-04-29T00:00:00 --until 2021-04-30T00:00:00 -o sim.csv\n"
      "  umbra voxel sim.csv --like dsm.tif --origin auto --resolution 1 -o map.ot \\\n"
      "      --height-raster heights.tif --height-png heights.png\n"
      "  umbra voxel --rays rays.csv --bounds 0,0,0,200,200,100 --update octomap -o map.bt");
  cmd->add_option("observations", o->observations,
                  "Observation tables (CSV or binary, `umbra obs` / `umbra simulate`), applied in "
                  "order");
  cmd->add_option("--rays", o->rays,
                  "Ray CSV: x0,y0,z0,x1,y1,z1 in the map's CRS, optionally state (los|blocked) or "
                  "p_los; without either every ray is free")
      ->take_all();
  cmd->add_option("--bounds", o->bounds,
                  "The map's box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX in the CRS (m)");
  cmd->add_option("--like", o->like,
                  "A DSM whose extent, height range (min - 1 m .. max + 5 m) and CRS give the box");
  cmd->add_option("--crs", o->crs,
                  "The map's projected CRS (EPSG:n or WKT); default: the --like DSM's");
  cmd->add_option("--resolution", o->resolution, "Voxel size, m")
      ->check(finite_in(0.01, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--origin", o->origin,
                  "The map frame's origin X,Y,Z in the CRS, or auto (the box's centre rounded to "
                  "256 voxels): keys and .bt/.ot coordinates are relative to it")
      ->capture_default_str();
  cmd->add_option("--update", o->update, "Update rule")
      ->check(CLI::IsMember({"noisy-or", "octomap"}))
      ->capture_default_str();
  cmd->add_flag(
      "--soft", o->soft,
      "octomap: scale the miss by P(LOS) and the hit by P(blocked) instead of classifying");
  cmd->add_option("--passes", o->passes,
                  "noisy-or: sweeps over the rays, each carrying 1/P of every ray's evidence")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--prior", o->prior, "noisy-or: occupancy of a voxel no ray has crossed")
      ->check(finite_in(1e-6, 0.49))
      ->capture_default_str();
  cmd->add_option("--config", o->config, "Sensor-model JSON (keys: --print-config, docs/voxel.md)");
  cmd->add_flag("--print-config", o->print_config, "Print the sensor model as JSON and exit");
  cmd->add_option("--position-samples", o->position_samples,
                  "Rays per observation, spread over the receiver's position sigma (weight 1/P): "
                  "--position-sigma / --position-sigma-v when given, else the table's "
                  "rx_sigma_h_m / rx_sigma_v_m columns (umbra simulate writes them)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--position-sigma", o->position_sigma,
                  "Horizontal receiver sigma per axis, m (every row's, over the table's columns)")
      ->check(finite_in(0, 100, "m"));
  cmd->add_option("--position-sigma-v", o->position_sigma_v,
                  "Vertical receiver sigma, m (every row's, over the table's columns)")
      ->check(finite_in(0, 100, "m"));
  cmd->add_option("--seed", o->seed, "Seed of the position samples")->capture_default_str();
  cmd->add_option("--update-map", o->update_map,
                  "Continue an existing map (.uvx or .ot keep log-odds; .bt only occupied/free)");
  cmd->add_option("-o,--output", o->output,
                  "The map: OctoMap .ot (log-odds) or .bt (binary), or umbra's tiled .uvx "
                  "directory (no OctoMap key limit; docs/formats.md)");
  cmd->add_option("--memory", o->memory,
                  "Bricks held in memory, e.g. 4G (default: no limit): in batches the others page "
                  "out by 256 x 256-voxel tiles to --swap-dir (a noisy-or batch over more tiles "
                  "than fit goes tile group by tile group), tile by tile it bounds the tiles "
                  "built at once. Gives the same map; .ot/.bt, raster and slice outputs read it "
                  "all back, a .uvx output does not");
  cmd->add_option("--order", o->order,
                  "How rays meet the map: rays (batches against the whole map: every rule, "
                  "backend and output), tiles (octomap rule, CPU, .uvx output: each 256 x "
                  "256-voxel tile built on its own from the rays' pieces in it, the same map in "
                  "far less time and memory), auto (tiles where they apply)")
      ->check(CLI::IsMember({"auto", "rays", "tiles"}))
      ->capture_default_str();
  cmd->add_option("--swap-dir", o->swap_dir,
                  "Where --memory pages tiles out (default: the system's temporary directory)");
  cmd->add_option("--height-raster", o->height_raster,
                  "GeoTIFF per voxel column: height_m, height_low_m, height_high_m, rays, los, "
                  "blocked");
  cmd->add_option("--height-png", o->height_png,
                  "PNG of the height band (viridis, the box's floor to top, with a legend)");
  cmd->add_option(
      "--slice-png", o->slice_png,
      "PNG of a vertical section along x: P(occupied) per voxel (with --slice-northing)");
  cmd->add_option("--slice-northing", o->slice_northing, "The section's northing in the CRS, m")
      ->check(finite_in(-1e8, 1e8, "m"));
  cmd->add_option("--entropy", o->entropy,
                  "GeoTIFF of every voxel's posterior entropy (bits of P(occupied)), a band per "
                  "voxel layer from the box's floor up; NaN where unknown");
  cmd->add_option("--footprints", o->footprints, "Building footprints (any OGR polygon layer)");
  cmd->add_option("--footprint-heights", o->footprint_heights,
                  "GeoJSON: every footprint with its fields plus height_m, height_low_m, "
                  "height_high_m, rays");
  cmd->add_flag("--json", o->json, "Print the run's summary as JSON");

  auto f = std::make_shared<FitOptions>();
  CLI::App* fit = cmd->add_subcommand(
      "fit-sensor",
      "Fit the sensor model to labelled signals: an observation table with the simulator's state\n"
      "column (los | diffracted | nlos | blocked) or a los column (1/0), or a smartLoc raw export\n"
      "(its NLOS flags; elevations from --nav at its ground truth). Prints both fitted models,\n"
      "their classification accuracy on the table and the empirical P(LOS) curve.\n"
      "  umbra voxel fit-sensor sim.csv -o sensor.json && umbra voxel obs.csv --config sensor.json "
      "...\n"
      "  umbra voxel fit-sensor tu_chemnitz_berlin_1_raw.csv --nav brdc1580.16n --nav "
      "brdc1580.16g");
  fit->add_option("table", f->table, "Labelled observation CSV, or a smartLoc raw export")
      ->required();
  fit->add_option("--nav", f->nav,
                  "RINEX navigation file(s), for a smartLoc raw export (its satellites' "
                  "elevations)");
  fit->add_option("--sp3", f->sp3, "Precise orbits (SP3), for a smartLoc raw export");
  fit->add_option("--config", f->config, "Starting model (its LOS curve is kept)");
  fit->add_option("-o,--output", f->output, "The more accurate fitted model as a --config JSON");
  fit->add_flag("--json", f->json, "Print the fit as JSON");
  fit->callback([f, &global] {
    apply_global_options(global);
    run_fit_sensor(*f);
  });
  cmd->callback([o, &global, fit, group] {
    if (fit->parsed()) return;  // the fit-sensor verb ran
    apply_global_options(global);
    if (group != nullptr && group->rank() != 0) log::set_quiet(true);  // rank 0 speaks
    run_voxel(*o, global, group);
  });
}

}  // namespace umbra::cli
