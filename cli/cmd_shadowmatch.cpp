// umbra shadowmatch DSM OBS: position from which satellites are received, matched against the
// building boundaries (SEMs) of candidate positions around the reported fix (seed 001).
#include <fmt/format.h>

#include <iostream>
#include <optional>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/sem_flags.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/map_observations.hpp"
#include "gnss/time.hpp"
#include "positioning/building_boundaries.hpp"
#include "positioning/map_tiles.hpp"
#include "positioning/shadow_matching.hpp"
#include "raster/building_footprints.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::cli {
namespace {

struct ShadowOptions {
  std::string dsm, observations, output, likelihood, dtm, footprints, cube,
      score = "probabilistic", estimate = "mean", motion = "auto";
  bool every_epoch = false;
  double building_height = 2.0;
  std::optional<double> street_azimuth;
  positioning::ShadowSettings settings;
  SemFlags sem;
};

void run_shadowmatch(ShadowOptions o, const GlobalOptions& global) {
  if (o.score == "probabilistic")
    o.settings.score = positioning::ShadowScore::probabilistic;
  else if (o.score == "binary")
    o.settings.score = positioning::ShadowScore::binary;
  else
    fail("--score '{}' is unknown (probabilistic, binary)", o.score);
  if (o.estimate == "mean")
    o.settings.estimate = positioning::ShadowEstimate::mean;
  else if (o.estimate == "argmax")
    o.settings.estimate = positioning::ShadowEstimate::argmax;
  else
    fail("--estimate '{}' is unknown (mean, argmax)", o.estimate);
  if (o.motion == "auto")
    o.settings.motion = positioning::ShadowMotion::automatic;
  else if (o.motion == "static")
    o.settings.motion = positioning::ShadowMotion::stationary;
  else if (o.motion == "moving")
    o.settings.motion = positioning::ShadowMotion::moving;
  else
    fail("--motion '{}' is unknown (auto, static, moving)", o.motion);
  o.settings.street_azimuth_deg = o.street_azimuth;
  o.settings.validate();
  kernels::SemSettings sem = o.sem.settings();
  const double antenna = sem.observer_height_m;

  const NamedPath inputs[] = {{"DSM", o.dsm},
                              {"OBSERVATIONS", o.observations},
                              {"--dtm", o.dtm},
                              {"--cube", o.cube},
                              {"--footprints", o.footprints}};
  const NamedPath outputs[] = {{"-o", o.output}, {"--likelihood", o.likelihood}};
  check_outputs_distinct(inputs, outputs);
  if (!o.likelihood.empty()) check_seekable_output(o.likelihood, "--likelihood");
  if (o.every_epoch && o.likelihood.empty()) fail("--every-epoch needs --likelihood FILE.tif");

  const auto keep = o.likelihood.empty() ? positioning::LikelihoodKeep::none
                    : o.every_epoch      ? positioning::LikelihoodKeep::every_epoch
                                         : positioning::LikelihoodKeep::last;
  gnss::ReceiverColumn receivers;
  const auto table = gnss::read_observations(o.observations, &receivers);
  positioning::ShadowRun run;
  if (positioning::is_tile_file(o.dsm)) {
    // From packed tiles: the candidates, boundaries and heights as packed; no DSM needed.
    if (!o.dtm.empty() || !o.cube.empty() || !o.footprints.empty())
      log::warn("{} is a tile file: --dtm, --footprints and --cube are not used", o.dsm);
    positioning::TileBoundaries tiles(o.dsm);
    if (std::abs(tiles.lattice().spacing - o.settings.grid_m) > 1e-9)
      fail("{}: the tiles hold a {} m candidate grid, not --grid {}", o.dsm,
           tiles.lattice().spacing, o.settings.grid_m);
    const auto placed =
        gnss::place_observations(table, tiles.crs_wkt(), o.dsm, tiles.grid_convergence_deg());
    run = positioning::shadow_match(placed, receivers, tiles, o.settings, keep);
  } else {
    const auto dsm = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
    const raster::Raster<float> heights = dsm.read_all();
    std::optional<raster::Raster<float>> dtm;
    if (!o.dtm.empty()) {
      dtm = raster::RasterSource::open(o.dtm, raster::GridCheck::metric_north_up).read_all();
      raster::require_frame_crs(o.dtm, dtm->georef.crs_wkt, heights.georef.crs_wkt, "the DSM is");
    } else if (o.footprints.empty()) {
      log::warn("no --dtm or --footprints: candidates on roofs are not excluded");
    }
    positioning::DsmCandidateRules rules{o.settings.grid_m, o.building_height, {}};
    if (!o.footprints.empty())
      rules.inside_footprint = raster::inside_buildings_mask(o.footprints, heights.georef);
    std::optional<raster::RasterSource> cube;
    if (!o.cube.empty())
      cube = raster::RasterSource::open(o.cube, raster::GridCheck::metric_north_up);
    const auto placed = gnss::place_observations(table, heights.georef.crs_wkt, o.dsm,
                                                 gnss::dsm_grid_convergence_deg(dsm));
    auto backend = make_backend(global);
    positioning::DsmBoundaries store(dsm, heights, dtm ? &*dtm : nullptr, sem, rules, *backend,
                                     cube ? &*cube : nullptr);
    if (cube && std::abs(store.settings().observer_height_m - antenna) > 1e-9)
      log::warn("{}: the cube's masks are at {} m above the DSM, not --observer-height {} m",
                o.cube, store.settings().observer_height_m, antenna);
    run = positioning::shadow_match(placed, receivers, store, o.settings, keep);
  }

  write_text_file(o.output.empty() ? "-" : o.output, [&](std::ostream& out) {
    out << "receiver,gps_week,tow_s,x,y,z,score,fix_x,fix_y,candidates,satellites,motion";
    if (o.street_azimuth) out << ",along_m,cross_m";
    out << '\n';
    for (const auto& p : run.track) {
      out << fmt::format("{},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.4f},{:.3f},{:.3f},{},{},{}",
                         p.receiver, gnss::gps_week(p.time), gnss::time_of_week(p.time), p.x, p.y,
                         p.z, p.score, p.fix_x, p.fix_y, p.candidates, p.satellites,
                         p.stationary ? "static" : "moving");
      if (o.street_azimuth) out << fmt::format(",{:.3f},{:.3f}", p.along_m, p.cross_m);
      out << '\n';
    }
  });
  if (!o.likelihood.empty() && run.likelihood) {
    const auto& l = *run.likelihood;
    const auto bands = static_cast<int>(l.bands.size());
    raster::GeoTiffWriter tif(o.likelihood, l.georef, bands, raster::PixelType::float32, NAN,
                              raster::Compression::deflate);
    std::vector<float> pixels(l.bands.front().size() * l.bands.size());
    for (std::size_t b = 0; b < l.bands.size(); ++b)
      for (std::size_t k = 0; k < l.bands[b].size(); ++k)
        pixels[k * l.bands.size() + b] = l.bands[b][k];
    tif.set_metadata("UMBRA_SHADOW_MATCHING", "posterior probability per candidate");
    tif.write_window(0, 0, l.georef.width, l.georef.height, pixels.data());
    tif.commit();
  }
  log::info("shadowmatch: {} epochs, {} boundaries in {:.2f} s, scoring {:.2f} ms per epoch",
            run.epochs, run.boundaries, run.boundary_seconds,
            run.epochs ? 1e3 * run.scoring_seconds / static_cast<double>(run.epochs) : 0.0);
}

}  // namespace

void add_shadowmatch_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ShadowOptions>();
  o->sem.observer_height = 1.5;
  o->sem.max_distance = 500;
  CLI::App* cmd = app.add_subcommand(
      "shadowmatch",
      "Shadow matching (seed 001): candidate positions on a --grid lattice in a --search square\n"
      "around each epoch's reported fix (cells where DSM - DTM > --building-height excluded),\n"
      "each with its building boundary (the SEM at DSM + --observer-height, computed once, or\n"
      "read from a bulk SEM --cube); every epoch scores each candidate by how well 'above the\n"
      "boundary = directly visible' explains what was received (probabilistic: P(visible |\n"
      "C/N0) ramps from --p-min to --p-max; binary: --binary-threshold; a missing satellite is\n"
      "--p-missing). Static receivers accumulate over epochs; moving ones run a grid filter.\n"
      "  umbra shadowmatch dsm.tif sim.csv --dtm dtm.tif -o track.csv --likelihood l.tif\n"
      "  umbra shadowmatch dsm.tif walk.csv --dtm dtm.tif --motion moving --street-azimuth 35");
  cmd->add_option("dsm", o->dsm,
                  "DSM (projected CRS in metres), or a tile file from `umbra tiles pack`")
      ->required();
  cmd->add_option("observations", o->observations,
                  "Observation table (umbra obs / simulate); its fixes are the initial positions, "
                  "a 'receiver' column separates receivers")
      ->required();
  cmd->add_option("-o,--output", o->output,
                  "Track CSV: receiver,gps_week,tow_s,x,y,z,score,fix_x,fix_y,candidates,"
                  "satellites,motion[,along_m,cross_m] (default: stdout)");
  cmd->add_option("--likelihood", o->likelihood,
                  "GeoTIFF of the first receiver's posterior over its candidates");
  cmd->add_flag("--every-epoch", o->every_epoch,
                "--likelihood gets one band per epoch (static receivers)");
  cmd->add_option("--dtm", o->dtm, "Terrain model: excludes building cells from the candidates");
  cmd->add_option("--footprints", o->footprints,
                  "Building footprints (any OGR source, CityJSON, CityGML): their cells are never "
                  "candidates (with or instead of --dtm)");
  cmd->add_option("--cube", o->cube, "Bulk SEM cube of the DSM: boundaries read, not computed");
  cmd->add_option("--grid", o->settings.grid_m, "Candidate spacing, m")
      ->check(finite_in(0.1, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--search", o->settings.search_m, "Side of the search square, m")
      ->check(finite_in(1, 5000, "m"))
      ->capture_default_str();
  cmd->add_option("--score", o->score, "probabilistic or binary")->capture_default_str();
  cmd->add_option("--estimate", o->estimate,
                  "mean (posterior-weighted mean of the --top candidates) or argmax")
      ->capture_default_str();
  cmd->add_option("--top", o->settings.top, "Candidates in the mean estimate")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--motion", o->motion,
                  "auto (static when the fixes stay within --static-radius RMS), static, moving")
      ->capture_default_str();
  cmd->add_option("--static-radius", o->settings.static_radius_m, "m")
      ->check(finite_in(0, 1000, "m"))
      ->capture_default_str();
  cmd->add_option("--fix-sigma", o->settings.fix_sigma_m,
                  "The fix as evidence: Gaussian sigma around the first fix (static) or each "
                  "epoch's (moving), m; 0: the fix only centres the search")
      ->check(finite_in(0, 1000, "m"))
      ->capture_default_str();
  cmd->add_option("--decorrelation", o->settings.decorrelation_s,
                  "Static: an epoch counts min(1, dt / this) of its score (successive skies are "
                  "not independent), s; 0: every epoch in full")
      ->check(finite_in(0, 3600, "s"))
      ->capture_default_str();
  cmd->add_option("--speed", o->settings.speed_mps, "Moving: random-walk speed, m/s")
      ->check(finite_in(0.01, 100, "m/s"))
      ->capture_default_str();
  cmd->add_option("--building-height", o->building_height,
                  "DSM - DTM above this is a building cell, m")
      ->check(finite_in(0.1, 100, "m"))
      ->capture_default_str();
  cmd->add_option("--cutoff", o->settings.cutoff_deg, "Satellites below are left out, deg")
      ->check(finite_in(0, 89, "deg"))
      ->capture_default_str();
  cmd->add_option("--cn0-low", o->settings.cn0_low_dbhz, "C/N0 at which P(visible) = --p-min")
      ->check(finite_in(0, 70, "dB-Hz"))
      ->capture_default_str();
  cmd->add_option("--cn0-high", o->settings.cn0_high_dbhz, "C/N0 at which P(visible) = --p-max")
      ->check(finite_in(0, 70, "dB-Hz"))
      ->capture_default_str();
  cmd->add_option("--p-min", o->settings.p_min,
                  "P(visible) at or below --cn0-low (binary: of a weak signal)")
      ->check(finite_in(0.001, 0.999))
      ->capture_default_str();
  cmd->add_option("--p-max", o->settings.p_max,
                  "P(visible) at or above --cn0-high (binary: of a strong signal)")
      ->check(finite_in(0.001, 0.999))
      ->capture_default_str();
  cmd->add_option("--p-missing", o->settings.p_missing,
                  "P(visible) of a satellite above the cut-off that was not received")
      ->check(finite_in(0.001, 0.999))
      ->capture_default_str();
  cmd->add_option("--binary-threshold", o->settings.binary_threshold_dbhz,
                  "binary: received at or above this C/N0 is 'visible', dB-Hz")
      ->check(finite_in(0, 70, "dB-Hz"))
      ->capture_default_str();
  cmd->add_option("--street-azimuth", o->street_azimuth,
                  "Street direction (deg clockwise from grid north): adds along_m, cross_m "
                  "(estimate - fix)")
      ->check(finite_in(-360, 360, "deg"));
  add_sem_flags(cmd, o->sem);
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_shadowmatch(*o, global);
  });
}

}  // namespace umbra::cli
