// umbra simulate: observations with known truth from a DSM (or footprints), orbits and receivers.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/orbit_loading.hpp"
#include "cli/sem_flags.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "raster/footprints.hpp"
#include "sim/simulator.hpp"

namespace umbra::cli {
namespace {

struct SimulateOptions {
  std::string dsm;
  std::string footprints, height_field = "height", ground, footprint_dsm;
  double cell = 1.0, ground_height = 0.0;
  std::vector<std::string> nav;
  std::string sp3;
  std::string static_file, walk_file, box, street;
  std::uint64_t random = 0;
  double speed = 1.4, pause = 20.0;
  std::string time, until;
  double rate = 1.0, cutoff = 5.0;
  std::uint64_t seed = 1;
  std::string config;
  bool print_config = false, json = false;
  std::string output;
  SemFlags sem;
};

sim::SignalModel signal_model(const SimulateOptions& o) {
  return o.config.empty() ? sim::SignalModel{} : sim::read_signal_model(o.config);
}

// The DSM to simulate on: the given one, or one burnt from footprints (kept at --footprint-dsm,
// else in a temporary file removed at the end).
struct DsmChoice {
  std::filesystem::path path;
  bool temporary = false;
  ~DsmChoice() {
    std::error_code ec;
    if (temporary) std::filesystem::remove(path, ec);
  }
};

void choose_dsm(const SimulateOptions& o, DsmChoice& choice) {
  if (!o.dsm.empty() == !o.footprints.empty())
    fail("simulate: give either a DSM or --footprints FILE (with heights), not both or neither");
  if (!o.dsm.empty()) {
    choice.path = o.dsm;
    return;
  }
  raster::FootprintFields fields;
  fields.height = o.height_field;
  fields.ground_m = o.ground_height;
  raster::FootprintDsmGrid grid;
  if (!o.ground.empty()) grid.ground = o.ground;
  grid.cell_m = o.cell;
  if (!o.footprint_dsm.empty()) {
    choice.path = o.footprint_dsm;
  } else {
    choice.path = std::filesystem::temp_directory_path() /
                  fmt::format("umbra-footprint-dsm-{}.tif", ::getpid());
    choice.temporary = true;
  }
  raster::write_footprint_dsm(o.footprints, fields, grid, choice.path);
  log::info("footprints: DSM burnt from {} into {}", o.footprints, choice.path.string());
}

sim::ReceiverPlan receiver_plan(const SimulateOptions& o, const raster::RasterSource& dsm,
                                const sim::TimeSpan& span) {
  const int modes = !o.static_file.empty() + !o.walk_file.empty() + (o.random > 0);
  if (modes != 1)
    fail(
        "simulate: choose the receivers with one of --static FILE.csv, --walk FILE.csv or "
        "--random N --box XMIN,YMIN,XMAX,YMAX");
  if (!o.static_file.empty()) {
    const auto points = raster::read_points_csv(o.static_file);
    return sim::static_receivers(points, span);
  }
  if (!o.walk_file.empty()) {
    const auto points = raster::read_points_csv(o.walk_file);
    return sim::walking_receiver(points, span, o.speed, o.pause);
  }
  if (o.box.empty()) fail("--random needs --box XMIN,YMIN,XMAX,YMAX (DSM CRS)");
  const sim::Box box = sim::parse_box(o.box, "--box");
  std::optional<raster::RasterSource> street;
  if (!o.street.empty())
    street = raster::RasterSource::open(o.street, raster::GridCheck::metric_north_up);
  const sim::GroundFilter on_dsm(dsm, street ? &*street : nullptr);
  return sim::random_receivers(o.random, box, span, o.seed,
                               [&](double x, double y) { return on_dsm(x, y); });
}

void run_simulate(const SimulateOptions& o, const GlobalOptions& global) {
  const sim::SignalModel model = signal_model(o);
  if (o.print_config) {
    std::cout << sim::signal_model_json(model) << "\n";
    return;
  }
  if (o.output.empty()) fail("simulate: give the output with -o OBS.csv");
  if (std::filesystem::path(o.output).extension() != ".csv")
    fail("simulate: -o {}: the simulated table is CSV (its truth columns have no binary form)",
         o.output);
  std::vector<NamedPath> inputs{
      {"DSM", o.dsm},         {"--footprints", o.footprints}, {"--ground", o.ground},
      {"--sp3", o.sp3},       {"--static", o.static_file},    {"--walk", o.walk_file},
      {"--street", o.street}, {"--config", o.config}};
  for (const auto& nav : o.nav) inputs.push_back({"--nav", nav});
  const NamedPath outputs[] = {{"-o", o.output}, {"--footprint-dsm", o.footprint_dsm}};
  check_outputs_distinct(inputs, outputs);
  DsmChoice choice;
  choose_dsm(o, choice);
  const auto dsm = raster::RasterSource::open(choice.path, raster::GridCheck::metric_north_up);
  const auto orbits = load_orbits(o.nav, o.sp3, "simulate");

  sim::TimeSpan span;
  span.rate_s = o.rate;
  if (!o.time.empty()) {
    span.start = gnss::parse_gps_time(o.time, "--time");
  } else if (const auto* broadcast = dynamic_cast<const gnss::BroadcastOrbits*>(orbits.get());
             broadcast != nullptr && broadcast->median_reference_time()) {
    span.start = std::floor(*broadcast->median_reference_time() / 3600.0) * 3600.0;
    log::info(
        "simulate: no --time; starting at week {} tow {:.0f}, the hour of the nav files' "
        "median ephemeris",
        gnss::gps_week(span.start), gnss::time_of_week(span.start));
  } else {
    fail("simulate: give the start with --time T");
  }
  span.end = o.until.empty() ? span.start + 1800.0 : gnss::parse_gps_time(o.until, "--until");
  if (span.end <= span.start) fail("--until must be after --time");

  const sim::ReceiverPlan plan = receiver_plan(o, dsm, span);
  sim::SimulationSettings settings;
  settings.sem = o.sem.settings();
  settings.cutoff_deg = o.cutoff;
  settings.seed = o.seed;
  settings.model = model;

  // The sky at the DSM's centre, nodes every 30 s (or at the epochs themselves when denser).
  // The site's height is left at 0: a few hundred metres turn a direction by 1e-5 deg.
  const raster::Georef& g = dsm.georef();
  const gnss::Vec3 site = gnss::EcefToDsm(dsm).to_ecef(g.transform.col_centre_x(g.width / 2),
                                                       g.transform.row_centre_y(g.height / 2), 0);
  const double node = plan.rate_s > 0 ? std::min(30.0, plan.rate_s) : 30.0;
  const gnss::SkyTable sky(*orbits, site, span.start, span.end + node, node);
  if (sky.satellites().empty())
    fail("simulate: the orbits cover no satellite between week {} tow {:.0f} and tow {:.0f}",
         gnss::gps_week(span.start), gnss::time_of_week(span.start), gnss::time_of_week(span.end));

  auto backend = make_backend(global);
  sim::SimulationStats stats;
  write_text_file(o.output, [&](std::ostream& out) {
    sim::write_simulated_csv_header(out);
    stats = sim::simulate(dsm, sky, plan, settings, *backend,
                          [&](std::span<const sim::SimulatedObservation> rows) {
                            sim::write_simulated_csv_rows(out, rows, plan);
                          });
  });
  log::info(
      "simulate: {} epochs, {} observations ({} received) from {} SEMs in {:.2f} s + {:.2f} "
      "s; wrote {}",
      stats.epochs, stats.rows, stats.received, stats.sem_cells, stats.sem_seconds,
      stats.signal_seconds, o.output);
  if (o.json) {
    nlohmann::ordered_json j;
    j["output"] = o.output;
    j["epochs"] = stats.epochs;
    j["observations"] = stats.rows;
    j["received"] = stats.received;
    for (const auto& [state, n] : stats.by_state) j["states"][sim::to_string(state)] = n;
    j["sem_cells"] = stats.sem_cells;
    j["sem_seconds"] = stats.sem_seconds;
    j["signal_seconds"] = stats.signal_seconds;
    j["satellites"] = sky.satellites().size();
    std::cout << j.dump(2) << "\n";
  }
}

}  // namespace

void add_simulate_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Observations whose truth is known: every satellite above --cutoff at every receiver epoch\n"
      "is checked against the SEM of the receiver's DSM cell and labelled los | diffracted |\n"
      "nlos | blocked; the signal model (docs/simulate.md, --config) gives its C/N0 or none, and\n"
      "the reported receiver position gets a Gaussian error. Same --seed, same bytes.\n"
      "  umbra simulate data/gothenburg/DSM_KRbig.tif --nav brdc.rnx --static pts.csv \\\n"
      "      --time 2016-06-06T11:00:00 --until 2016-06-06T11:30:00 -o sim.csv\n"
      "  umbra simulate dsm.tif --nav brdc.rnx --random 100000 \\\n"
      "      --box 147750,6398600,147900,6398750 -o random.csv\n"
      "  umbra simulate --footprints buildings.gpkg --height-field height --nav brdc.rnx \\\n"
      "      --walk loop.csv -o walk.csv");
  cmd->add_option("dsm", o->dsm, "DSM (projected CRS in metres)");
  cmd->add_option("--footprints", o->footprints,
                  "Instead of a DSM: building footprints (any OGR vector) burnt onto --ground or "
                  "a flat plane at --ground-height");
  cmd->add_option("--height-field", o->height_field, "Footprint attribute: height above ground (m)")
      ->capture_default_str();
  cmd->add_option("--ground", o->ground, "Ground DEM the footprints stand on (its grid is used)");
  cmd->add_option("--ground-height", o->ground_height, "Flat ground height without --ground (m)")
      ->capture_default_str()
      ->check(finite_in(-1000, 10000, "m"));
  cmd->add_option("--cell", o->cell, "Cell size of the footprint DSM without --ground (m)")
      ->capture_default_str()
      ->check(finite_in(0.01, 1000, "m"));
  cmd->add_option("--footprint-dsm", o->footprint_dsm, "Keep the footprint DSM at this path");
  cmd->add_option("--nav", o->nav, "RINEX navigation file(s) (broadcast orbits)");
  cmd->add_option("--sp3", o->sp3, "SP3 precise orbits instead of --nav");
  cmd->add_option("--static", o->static_file,
                  "CSV of static receivers: columns x,y in the DSM's CRS (id or name optional)");
  cmd->add_option("--walk", o->walk_file,
                  "CSV of waypoints x,y walked as a loop, pausing --pause s at each");
  cmd->add_option("--speed", o->speed, "Walking speed (m/s)")
      ->capture_default_str()
      ->check(finite_in(0.01, 1000, "m/s"));
  cmd->add_option("--pause", o->pause, "Pause at each waypoint (s)")
      ->capture_default_str()
      ->check(finite_in(0, 86400, "s"));
  cmd->add_option("--random", o->random,
                  "N receivers uniform in --box and in time over [--time, --until)");
  cmd->add_option("--box", o->box, "XMIN,YMIN,XMAX,YMAX in the DSM's CRS for --random");
  cmd->add_option("--street", o->street,
                  "With --random: a terrain model on the DSM's grid; receivers only where the "
                  "DSM is within 0.5 m of it (streets and yards, not roofs)");
  cmd->add_option("--time", o->time,
                  "Start, GPS time (2016-06-06T11:00:00 or WEEK:TOW); default: the hour of the "
                  "nav files' median ephemeris");
  cmd->add_option("--until", o->until, "End (default: --time + 30 min)");
  cmd->add_option("--rate", o->rate, "Epoch spacing of static and walking receivers (s)")
      ->capture_default_str()
      ->check(finite_in(0.01, 86400, "s"));
  cmd->add_option("--cutoff", o->cutoff, "Satellites below this elevation are left out (deg)")
      ->capture_default_str()
      ->check(finite_in(0, 89.9, "deg"));
  cmd->add_option("--seed", o->seed, "Random seed (noise, NLOS draws, position errors, --random)")
      ->capture_default_str();
  cmd->add_option("--config", o->config, "Signal-model JSON (keys in docs/simulate.md)");
  cmd->add_flag("--print-config", o->print_config, "Print the signal model in effect and exit");
  cmd->add_option("-o,--output", o->output, "Observation table with truth (.csv)");
  cmd->add_flag("--json", o->json, "Print a JSON summary (counts per state, timings)");
  add_sem_flags(cmd, o->sem);
  cmd->get_option("--observer-height")->description("Antenna height above the DSM surface (m)");
  o->sem.observer_height = 1.5;
  cmd->get_option("--observer-height")->default_str("1.5");
  cmd->add_option("--antenna-height", o->sem.observer_height, "The same as --observer-height")
      ->excludes("--observer-height");
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_simulate(*o, global);
  });
}

}  // namespace umbra::cli
