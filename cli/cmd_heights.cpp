// umbra heights OBS FOOTPRINTS: building heights from the signals that cross each footprint
// (seed 000, Sections 2-3): composite-image edges, 4PL, LOWESS, regression spline and the 4PL-B
// baseline, with bootstrap ranges; the voxel baseline and the joint likelihood fit of every
// roof; CSV, GeoJSON, LOD1 CityJSON and the paper's figures.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/map_observations.hpp"
#include "gnss/receiver_sigmas.hpp"
#include "kernels/footprint_rays_common.h"
#include "mapping/building_heights.hpp"
#include "mapping/height_outputs.hpp"
#include "mapping/height_plots.hpp"
#include "mapping/joint_roofs.hpp"
#include "mapping/voxel_baseline.hpp"
#include "raster/building_footprints.hpp"
#include "raster/footprint_cells.hpp"
#include "raster/footprint_geometry.hpp"
#include "raster/gdal_io.hpp"
#include "voxel/footprint_roofs.hpp"

namespace umbra::cli {
namespace {

struct HeightsOptions {
  std::string observations, footprints, output, geojson, cityjson, plots, peaks, dtm;
  std::string method = "edge", occluders = "first", derivative = "sg", impute = "10";
  std::string clutter = "map";
  std::string position_sigma = "0";  // a sigma in metres, or "table": each row's rx_sigma_h_m
  raster::BuildingOptions buildings;
  mapping::SignalSettings signals;
  mapping::HeightSettings heights;
  voxel::FootprintRoofSettings voxel;
  mapping::JointSettings joint;
  std::string sensor_config;
  std::optional<double> voxel_top;  // default: --max-rise
  int max_plots = 50;
};

// `--position-sigma table`: every row's rx_sigma_h_m, refused naming the table and the row
// where it has none.
std::vector<double> table_sigmas(const std::string& path,
                                 const std::vector<gnss::TextColumn>& columns) {
  const gnss::ReceiverSigmas sigmas = gnss::parse_receiver_sigmas(path, columns);
  if (!columns[0].found)
    fail("{}: --position-sigma table needs an {} column (umbra simulate writes it)", path,
         gnss::kReceiverSigmaColumns[0]);
  for (std::size_t i = 0; i < sigmas.h_m.size(); ++i)
    if (!std::isfinite(sigmas.h_m[i]))
      fail("{}: data row {}: no {} for --position-sigma table", path, i + 1,
           gnss::kReceiverSigmaColumns[0]);
  return sigmas.h_m;
}

void run_heights(HeightsOptions o, const GlobalOptions& global) {
  const NamedPath inputs[] = {{"OBSERVATIONS", o.observations},
                              {"FOOTPRINTS", o.footprints},
                              {"--dtm", o.dtm},
                              {"--sensor-config", o.sensor_config}};
  const NamedPath outputs[] = {
      {"-o", o.output}, {"--geojson", o.geojson}, {"--cityjson", o.cityjson}, {"--peaks", o.peaks}};
  check_outputs_distinct(inputs, outputs);
  o.heights.methods = mapping::parse_methods(o.method);
  o.heights.occluders = mapping::parse_occluders(o.occluders);
  if (o.derivative == "sg")
    o.heights.composite.derivative = mapping::EdgeDerivative::savitzky_golay;
  else if (o.derivative == "gaussian")
    o.heights.composite.derivative = mapping::EdgeDerivative::gaussian;
  else
    fail("--derivative '{}' is unknown (sg, gaussian)", o.derivative);
  if (o.impute == "none") {
    o.signals.impute_dbhz = NAN;
  } else {
    char* end = nullptr;
    o.signals.impute_dbhz = std::strtod(o.impute.c_str(), &end);
    if (end == o.impute.c_str() || *end != '\0')
      fail("--impute '{}' is not a C/N0 in dB-Hz or 'none'", o.impute);
  }
  o.signals.validate();
  o.heights.validate();
  const auto asked = [&](mapping::HeightMethod m) {
    return std::find(o.heights.methods.begin(), o.heights.methods.end(), m) !=
           o.heights.methods.end();
  };
  const bool voxel_baseline = asked(mapping::HeightMethod::voxel);
  const bool joint = asked(mapping::HeightMethod::joint);
  if (!o.sensor_config.empty())
    o.voxel.sensor = o.joint.sensor = voxel::read_sensor_model(o.sensor_config);
  o.voxel.rise_m = o.voxel_top.value_or(o.signals.max_rise_m);
  if (voxel_baseline) o.voxel.validate();
  o.joint.clutter_voxel = o.voxel;
  if (o.clutter == "map")
    o.joint.clutter_map = true;
  else if (o.clutter == "elevation")
    o.joint.clutter_map = false;
  else
    fail("--clutter '{}' is unknown (map, elevation)", o.clutter);
  o.joint.step_m = o.heights.step_m;
  o.joint.seed = o.heights.seed;
  const bool own_sigma = o.position_sigma == "table";
  if (!own_sigma) {
    const std::optional<double> sigma = csv::to_number(o.position_sigma);
    if (!sigma || !(*sigma >= 0 && *sigma <= 100))
      fail("--position-sigma '{}' is not a sigma in 0 .. 100 m or 'table'", o.position_sigma);
    o.joint.position_sigma_m = *sigma;
  }
  if (joint) o.joint.validate();

  const auto start = std::chrono::steady_clock::now();
  const raster::BuildingSet buildings = raster::read_buildings(o.footprints, o.buildings);
  log::info("heights: {} footprints from {} ({})", buildings.buildings.size(), o.footprints,
            raster::crs_name(buildings.crs_wkt));
  // The terrain is read (and its CRS checked) before the work, not after it.
  std::optional<raster::Raster<float>> dtm;
  if (!o.dtm.empty()) {
    dtm = raster::RasterSource::open(o.dtm, raster::GridCheck::metric_north_up).read_all();
    raster::require_frame_crs(o.dtm, dtm->georef.crs_wkt, buildings.crs_wkt,
                              "the footprints are placed");
  }
  std::vector<gnss::TextColumn> sigma_columns;
  if (own_sigma && joint) sigma_columns = gnss::receiver_sigma_columns();
  const std::vector<gnss::Observation> table = gnss::read_observations(
      o.observations, nullptr, sigma_columns.empty() ? nullptr : &sigma_columns);
  if (table.empty()) fail("{}: no observations", o.observations);
  if (own_sigma && joint) o.joint.row_sigma_h_m = table_sigmas(o.observations, sigma_columns);
  const gnss::MapObservations obs =
      gnss::place_observations(table, buildings.crs_wkt, o.observations);
  auto backend = make_backend(global);
  const mapping::FootprintSignals signals =
      mapping::cross_footprints(obs, buildings, o.signals, *backend);
  log::info(
      "heights: {} observations, {} paths enter a footprint ({} crossings; {} missing signals "
      "imputed, {} paths from inside a footprint dropped, {} unusable rows) on {}",
      obs.size(), signals.paths(), signals.crossings.size(), signals.missing_imputed,
      signals.paths_inside, signals.unusable, backend->name());
  if (signals.paths_beyond_capacity > 0)
    log::warn("heights: {} paths enter more than {} footprints; the nearest {} are used",
              signals.paths_beyond_capacity, kFootprintRayCapacity, kFootprintRayCapacity);
  std::vector<mapping::FootprintEstimate> estimates =
      mapping::estimate_heights(signals, o.heights, !o.plots.empty());
  std::optional<voxel::HeightRaster> voxel_map;  // the baseline's, for the joint fit's clutter
  if (voxel_baseline) {
    std::vector<raster::PlanPolygon> polygons;
    for (const raster::Building& b : buildings.buildings)
      polygons.push_back(raster::make_plan_polygon(b.rings));
    voxel::FootprintRoofs roofs = voxel::footprint_roofs(obs, polygons, o.voxel, *backend);
    mapping::set_voxel_readings(estimates, roofs.roofs, o.signals.height_offset_m, signals);
    const voxel::Box3& box = roofs.volume.bounds;
    log::info(
        "heights: voxel baseline: {} rays, {} voxels at {:g} m in {:.1f},{:.1f},{:.1f} .. "
        "{:.1f},{:.1f},{:.1f}, {:.1f} s",
        roofs.rays, roofs.voxels, o.voxel.resolution_m, box.min[0], box.min[1], box.min[2],
        box.max[0], box.max[1], box.max[2], roofs.seconds);
    voxel_map = std::move(roofs.heights);
  }
  if (joint) {
    const auto joint_start = std::chrono::steady_clock::now();
    const mapping::JointFit fit = mapping::fit_joint_roofs(
        obs, buildings, o.signals, o.joint, *backend, voxel_map ? &*voxel_map : nullptr);
    mapping::set_external_readings(estimates, mapping::HeightMethod::joint, fit.roofs, signals,
                                   o.heights.min_signals);
    log::info(
        "heights: joint: {} epochs, {} candidate positions each ({} inside a footprint, {} epochs "
        "with all inside), {} sweeps; {} cells, {} sweeps; {:.1f} s (stages: {:.1f} s); share "
        "blocked by no footprint per 5 degrees of elevation: {:.2f}",
        fit.epochs, fit.candidates, fit.positions_inside, fit.epochs_inside, fit.sweeps, fit.cells,
        fit.cell_sweeps,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - joint_start).count(),
        fmt::join(fit.seconds, " "), fmt::join(fit.clutter, " "));
    if (o.joint.clutter_map)
      log::info(
          "heights: joint: {} of {} signals pass under the clutter map; their share blocked by "
          "no footprint per 5 degrees: {:.2f}",
          fit.signals_under_map, obs.size(), fmt::join(fit.clutter_under_map, " "));
  }

  mapping::HeightReport report{buildings, estimates, {}};
  report.ground_m.assign(buildings.buildings.size(), NAN);
  if (dtm) {
    std::size_t covered = 0;
    for (std::size_t f = 0; f < buildings.buildings.size(); ++f) {
      report.ground_m[f] = raster::percentile(
          raster::cells_inside(*dtm, raster::make_plan_polygon(buildings.buildings[f].rings)), 50);
      covered += std::isfinite(report.ground_m[f]);
    }
    if (covered < buildings.buildings.size())
      log::warn(
          "heights: {} of {} footprints have no DTM cell inside them: their heights are roof "
          "elevations",
          buildings.buildings.size() - covered, buildings.buildings.size());
  } else {
    for (std::size_t f = 0; f < buildings.buildings.size(); ++f)
      report.ground_m[f] = buildings.buildings[f].ground_m;
  }
  std::size_t found = 0;
  for (std::size_t f = 0; f < estimates.size(); ++f)
    found += report.first_reading(f) != nullptr && std::isfinite(report.first_reading(f)->roof_m);
  log::info("heights: {} of {} footprints have a {} height ({:.1f} s)", found, estimates.size(),
            mapping::method_name(o.heights.methods.front()),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());

  if (o.output.empty() || o.output == "-") {
    mapping::write_heights_csv(std::cout, report);
  } else {
    write_text_file(o.output, [&](std::ostream& out) { mapping::write_heights_csv(out, report); });
    log::info("wrote {}", o.output);
  }
  if (!o.peaks.empty()) {
    write_text_file(o.peaks, [&](std::ostream& out) { mapping::write_peaks_csv(out, report); });
    log::info("wrote {}", o.peaks);
  }
  if (!o.geojson.empty()) {
    mapping::write_heights_geojson(o.geojson, o.footprints, report);
    log::info("wrote {}", o.geojson);
  }
  if (!o.cityjson.empty()) {
    mapping::write_lod1_cityjson(o.cityjson, report);
    log::info("wrote {}", o.cityjson);
  }
  if (!o.plots.empty()) {
    std::filesystem::create_directories(o.plots);
    int written = 0;
    for (std::size_t f = 0; f < estimates.size() && written < o.max_plots; ++f) {
      const mapping::FootprintEstimate& e = estimates[f];
      if (e.samples.size() < o.heights.min_signals) continue;
      const std::string stem = safe_file_stem(buildings.buildings[f].id);
      const std::string title =
          fmt::format("footprint {}: {} signals", buildings.buildings[f].id, e.samples.size());
      const mapping::CompositeImage image = mapping::composite_of(e.samples, o.heights.composite);
      const mapping::HeightCurve edge = mapping::edge_profile(image);
      const std::filesystem::path dir(o.plots);
      mapping::write_composite_png(dir / (stem + "_composite.png"), image, title, edge.height_m);
      mapping::write_composite_geotiff(dir / (stem + "_composite.tif"), image);
      mapping::write_curves_png(dir / (stem + "_curves.png"), title, e.samples, e,
                                o.heights.step_m);
      ++written;
    }
    log::info("wrote the figures of {} footprints to {}", written, o.plots);
  }
}

}  // namespace

void add_heights_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<HeightsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "heights",
      "Building heights from GNSS signal strength (seed 000): every signal whose path crosses a\n"
      "footprint gives an intersection height z_rx + d tan(el) and a C/N0; the roof is where the\n"
      "C/N0 rises most. Methods: edge (composite image, Gaussian blur along the perimeter,\n"
      "Savitzky-Golay or Gaussian vertical derivative), 4pl (least squares; height c - 1.5/b, and\n"
      "4pl_inflection = c), lowess (span 0.7, tricube, robustness iterations), spline (cubic,\n"
      "knots every max(5 m, 10 % of the data)), 4plb (Lines & Basiri's classification baseline,\n"
      "fitted per footprint), voxel (the Bayes-rule voxel baseline: a noisy-or map of all the\n"
      "observations, read per footprint as umbra voxel does), joint (every footprint's roof, then\n"
      "its cells', fitted together to all the signals by maximum likelihood, each epoch a mixture\n"
      "over candidate true positions within --position-sigma). Heights are above --dtm (or a 3D\n"
      "source's ground), else roof elevations in the receivers' height frame.\n"
      "  umbra heights sim.csv buildings.geojson --method all --dtm dtm.tif -o heights.csv\n"
      "  umbra heights sim.csv buildings.geojson --method spline,voxel --dtm dtm.tif\n"
      "  umbra heights walk.csv buildings.gpkg --method joint --position-sigma 2 --dtm dtm.tif\n"
      "  umbra heights walk.csv city.json --method lowess --cityjson lod1.city.json --plots figs");
  cmd->add_option("observations", o->observations,
                  "Observation table (umbra obs / simulate, .csv or .bin)")
      ->required();
  cmd->add_option(
         "footprints", o->footprints,
         "Footprints: any OGR vector (GeoJSON, Shapefile, GeoPackage, SpatiaLite), CityGML 2.0 "
         "or CityJSON 1.0/1.1/2.0")
      ->required();
  cmd->add_option("--method", o->method,
                  "edge|4pl|lowess|spline|4plb|voxel|joint|all, or a comma list (the first one "
                  "fills --geojson and --cityjson; all is the five signal-strength methods, add "
                  "the others as all,voxel,joint)")
      ->capture_default_str();
  cmd->add_option("--voxel-resolution", o->voxel.resolution_m,
                  "voxel, and joint's --clutter map: voxel size of the noisy-or map, m")
      ->check(finite_in(0.05, 20, "m"))
      ->capture_default_str();
  cmd->add_option(
         "--voxel-margin", o->voxel.margin_m,
         "voxel, joint's clutter map: its box is the footprints' extent widened by this, m")
      ->check(finite_in(0, 10000, "m"))
      ->capture_default_str();
  cmd->add_option(
         "--voxel-top", o->voxel_top,
         "voxel, joint's clutter map: its box reaches this far above the highest receiver, m "
         "(default: --max-rise; a city's tallest roof plus a few metres gives the same roofs "
         "sooner)")
      ->check(finite_in(1, 2000, "m"));
  cmd->add_option("--sensor-config,--voxel-config", o->sensor_config,
                  "voxel, joint: sensor-model JSON (umbra voxel --print-config; default: its "
                  "defaults)");
  cmd->add_option("--position-sigma", o->position_sigma,
                  "joint: the receivers' position error, sigma per horizontal axis, m (0: the "
                  "reported positions are taken as true), or table: each epoch's own, from the "
                  "table's rx_sigma_h_m column (umbra simulate writes it)")
      ->capture_default_str();
  cmd->add_option("--roof-depths", o->joint.roof_depths_m,
                  "joint: the roof models tried per footprint, ascending: a path of elevation el "
                  "entering at z is blocked iff z < top - depth tan(el) (0: a flat roof; a "
                  "pitched roof's ridge some metres in from the wall), m")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--joint-cell", o->joint.cell_m,
                  "joint: then cut every footprint into cells of this size, each with its own "
                  "roof near its footprint's, and read the footprint's height as "
                  "--roof-percentile of its cells' (0: one roof per footprint), m")
      ->check(finite_in(0, 50, "m"))
      ->capture_default_str();
  cmd->add_option("--cell-prior", o->joint.cell_prior_m,
                  "joint: scale of the Laplace prior that ties a cell's roof to its footprint's, m")
      ->check(finite_in(0.01, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--clutter", o->clutter,
                  "joint: what blocks signals besides the footprints: map (a share per elevation "
                  "for the signals whose path passes under the voxel map's columns outside the "
                  "footprints, set by --voxel-*, and another for the rest) or elevation (one "
                  "share per elevation)")
      ->capture_default_str();
  cmd->add_option("--clutter-margin", o->joint.clutter_margin_m,
                  "joint, --clutter map: the map's columns this close to a footprint are its own "
                  "(position error smears its walls outwards), m")
      ->check(finite_in(0, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--roof-percentile", o->joint.roof_percentile,
                  "joint with cells: the footprint's height is this percentile of its cells' roofs")
      ->check(finite_in(0, 100))
      ->capture_default_str();
  cmd->add_option("--position-samples", o->joint.position_samples,
                  "joint: candidate true positions per epoch where its sigma is > 0")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("-o,--output", o->output,
                  "Per-footprint CSV: id,method,height_m,low_m,high_m,signals,i8,iinf,roof_m,"
                  "ground_m,reference_m (default: stdout)");
  cmd->add_option("--geojson", o->geojson, "The footprints with height_m of the first method");
  cmd->add_option("--cityjson", o->cityjson, "LOD1 CityJSON 2.0: footprints extruded to the roof");
  cmd->add_option("--peaks", o->peaks,
                  "Every gradient peak: id,method,rank,height_m,strength_db_per_m,width_m");
  cmd->add_option("--plots", o->plots,
                  "Directory for per-footprint figures: composite image (PNG + GeoTIFF, Fig. 8) "
                  "and curves (Fig. 5)");
  cmd->add_option("--max-plots", o->max_plots, "At most this many footprints' figures")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--dtm", o->dtm,
                  "Terrain raster in the footprints' CRS: heights above its median inside each "
                  "footprint");
  cmd->add_option("--id-field", o->buildings.id_field,
                  "Footprint id attribute (default: the first of id, gml_id, lokaalid, fid)");
  cmd->add_option("--reference-field", o->buildings.reference_field,
                  "Height attribute kept as reference_m ('' for none)")
      ->capture_default_str();
  cmd->add_option("--crs", o->buildings.crs,
                  "Projected CRS to work in (default: the footprints' own, or their UTM zone)");
  cmd->add_option("--impute", o->impute,
                  "C/N0 given to missing signals (predicted, not received), dB-Hz, or 'none'")
      ->capture_default_str();
  cmd->add_option("--min-elevation", o->signals.min_elevation_deg, "Signals above this, degrees")
      ->check(finite_in(0, 89.9, "deg"))
      ->capture_default_str();
  cmd->add_option("--max-rise", o->signals.max_rise_m,
                  "Crossings at most this far above the receiver, m")
      ->check(finite_in(1, 2000, "m"))
      ->capture_default_str();
  cmd->add_option("--height-offset", o->signals.height_offset_m,
                  "Subtracted from the receivers' ellipsoidal heights to reach the footprints' "
                  "height frame (the geoid undulation, e.g. 43 in Delft for NAP), m")
      ->check(finite_in(-200, 200, "m"))
      ->capture_default_str();
  cmd->add_option("--occluders", o->occluders,
                  "estimated: a path counts for a footprint only above every nearer footprint's "
                  "first-pass roof; first: only the first footprint a path enters; ignore: every "
                  "crossing (the paper's)")
      ->capture_default_str();
  cmd->add_option("--bootstrap", o->heights.bootstrap, "Bootstrap replicates for low_m/high_m")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  cmd->add_option("--seed", o->heights.seed, "Bootstrap seed (same output at any --threads)")
      ->capture_default_str();
  cmd->add_option("--min-signals", o->heights.min_signals, "Fewer signals: no height")
      ->check(CLI::Range(8, 100000000))
      ->capture_default_str();
  cmd->add_option("--step", o->heights.step_m, "Height grid of the univariate curves, m")
      ->check(finite_in(0.01, 5, "m"))
      ->capture_default_str();
  cmd->add_option("--span", o->heights.lowess.span, "LOWESS span (fraction of the signals)")
      ->check(finite_in(0.01, 1))
      ->capture_default_str();
  cmd->add_option("--lowess-degree", o->heights.lowess.degree, "LOWESS local polynomial degree")
      ->check(CLI::Range(1, 3))
      ->capture_default_str();
  cmd->add_option("--robustness-iterations", o->heights.lowess.robustness_iterations,
                  "LOWESS robustness iterations")
      ->check(CLI::Range(0, 20))
      ->capture_default_str();
  cmd->add_option("--perimeter-bin", o->heights.composite.perimeter_bin_m,
                  "Composite image column width, m")
      ->check(finite_in(0.05, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--height-bin", o->heights.composite.height_bin_m,
                  "Composite image row height, m")
      ->check(finite_in(0.05, 10, "m"))
      ->capture_default_str();
  cmd->add_option("--blur", o->heights.composite.blur_sigma_m,
                  "Horizontal Gaussian sigma along the perimeter, m")
      ->check(finite_in(0, 1000, "m"))
      ->capture_default_str();
  cmd->add_option("--derivative", o->derivative,
                  "Vertical derivative: sg (Savitzky-Golay) or gaussian")
      ->capture_default_str();
  cmd->add_option("--sg-window", o->heights.composite.sg_window,
                  "Savitzky-Golay window, rows (odd)")
      ->capture_default_str();
  cmd->add_option("--sg-order", o->heights.composite.sg_order, "Savitzky-Golay polynomial order")
      ->capture_default_str();
  cmd->add_option("--sg-derivative", o->heights.composite.sg_derivative,
                  "Savitzky-Golay derivative order (the edge is the first)")
      ->capture_default_str();
  cmd->add_option("--derivative-sigma", o->heights.composite.derivative_sigma_m,
                  "Gaussian derivative sigma, m")
      ->check(finite_in(0.01, 100, "m"))
      ->capture_default_str();
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_heights(*o, global);
  });
}

}  // namespace umbra::cli
