// umbra sampling metrics | study: the sample-size metrics and the sampling-efficiency study of
// the 3D-mapping paper (seed 000, Section 4).
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/orbit_loading.hpp"
#include "core/data_dir.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/observation_binary.hpp"
#include "raster/points.hpp"
#include "sampling/metrics.hpp"
#include "sampling/study.hpp"
#include "sampling/study_report.hpp"

namespace umbra::cli {
namespace {

struct MetricsOptions {
  std::string observations, footprints;
  std::string height_field = "height", base_field;
  double ground = 0.0;
  std::string output;
  bool json = false;
};

void run_metrics(const MetricsOptions& o) {
  const NamedPath inputs[] = {{"OBSERVATIONS", o.observations}, {"FOOTPRINTS", o.footprints}};
  const NamedPath outputs[] = {{"-o", o.output}};
  check_outputs_distinct(inputs, outputs);
  raster::FootprintFields fields;
  fields.height = o.height_field;
  fields.base = o.base_field;
  fields.ground_m = o.ground;
  const raster::FootprintSet footprints = raster::read_footprints(o.footprints, fields);
  const std::vector<gnss::Observation> obs = gnss::read_observations(o.observations);
  const auto metrics = sampling::sampling_metrics(obs, footprints, o.footprints);
  log::info("sampling metrics: {} observations, {} footprints", obs.size(), metrics.size());
  if (o.json) {
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const auto& m : metrics) {
      nlohmann::ordered_json f;
      f["footprint"] = m.id;
      f["height_m"] = m.height_m;
      f["roof_m"] = m.roof_m;
      f["receivers_inside"] = m.receivers_inside;
      for (std::size_t k = 0; k < m.intersections.size(); ++k)
        f[sampling::metric_name(sampling::kIntersectionDistances[k])] = m.intersections[k];
      for (std::size_t k = 0; k < m.windows.size(); ++k)
        f[fmt::format("W_{}", sampling::kWindowCounts[k])] =
            m.windows[k] ? nlohmann::ordered_json(*m.windows[k]) : nlohmann::ordered_json();
      j.push_back(f);
    }
    std::cout << j.dump(2) << "\n";
  }
  if (!o.output.empty()) {
    write_text_file(o.output,
                    [&](std::ostream& out) { sampling::write_metrics_csv(out, metrics); });
    if (o.output != "-") log::info("wrote {}", o.output);
  } else if (!o.json) {
    sampling::write_metrics_csv(std::cout, metrics);
  }
}

struct StudyOptions {
  std::vector<std::string> nav;
  std::string date;
  std::string site = "528000,183000", site_crs = "EPSG:27700";
  std::string out_dir = "sampling-study";
  bool json = false;
  sampling::StudySettings settings;
};

void run_study(StudyOptions o) {
  if (o.nav.empty()) {
    // The bundled multi-GNSS nav file of 2016-06-06.
    o.nav.push_back(
        bundled_file("gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx", "give --nav")
            .string());
  }
  const auto orbits = load_orbits(o.nav, "", "sampling study");
  const auto* broadcast = dynamic_cast<const gnss::BroadcastOrbits*>(orbits.get());
  gnss::GpsSeconds day = 0;
  if (!o.date.empty()) {
    day = gnss::parse_gps_time(o.date + "T00:00:00", "--date");
  } else {
    const auto median = broadcast->median_reference_time();
    if (!median) fail("sampling study: the nav files hold no usable ephemeris");
    day = std::floor(*median / gnss::kSecondsPerDay) * gnss::kSecondsPerDay;
  }
  o.settings.start = day;
  o.settings.end = day + gnss::kSecondsPerDay;

  const raster::WorldPoint at = raster::parse_point(o.site, "--site");
  const gnss::EcefToDsm frame(o.site_crs, "--site-crs");
  const gnss::Vec3 site = frame.to_ecef(at.x, at.y, 0.0);
  const gnss::SkyTable sky(*orbits, site, o.settings.start, o.settings.end, 30.0);
  const sampling::StudyResult r = sampling::run_sampling_study(sky, o.settings);

  sampling::StudyContext context;
  context.nav = o.nav;
  context.site = o.site + " (" + o.site_crs + ")";
  const gnss::Geodetic geo = gnss::geodetic_from_ecef(site);
  context.site_lat_deg = geo.lat_deg;
  context.site_lon_deg = geo.lon_deg;
  context.satellites = sky.satellites();
  std::filesystem::create_directories(o.out_dir);
  sampling::write_study_outputs(o.out_dir, o.settings, r, context);
  if (o.json)
    std::cout << sampling::study_json(o.settings, r, context) << "\n";
  else
    std::cout << sampling::study_text(o.settings, r, context);
}

}  // namespace

void add_sampling_command(CLI::App& app, const GlobalOptions& global) {
  CLI::App* cmd = app.add_subcommand(
      "sampling",
      "Seed 000, Section 4: how much a set of GNSS observations is worth for mapping a\n"
      "building's height (metrics), and where and when observations are worth taking (study).");
  cmd->require_subcommand(1);

  auto m = std::make_shared<MetricsOptions>();
  CLI::App* metrics = cmd->add_subcommand(
      "metrics",
      "I_d (observations whose path crosses into the footprint within d m of the roof, for d =\n"
      "1 2 4 8 16 inf) and W_n (the smallest d with I_d >= n, n = 1 10 100 1000) per footprint.\n"
      "Receiver heights are ellipsoidal (as `umbra obs`/`simulate` write them): give roofs in the\n"
      "same frame with --base-field or --ground.\n"
      "  umbra sampling metrics sim.csv buildings.gpkg --height-field height --ground 45.2");
  metrics->add_option("observations", m->observations, "Observation table (.csv or .bin)")
      ->required();
  metrics->add_option("footprints", m->footprints, "Building footprints (any OGR vector)")
      ->required();
  metrics->add_option("--height-field", m->height_field, "Building height attribute (m)")
      ->capture_default_str();
  metrics->add_option("--base-field", m->base_field,
                      "Attribute with each building's ground elevation (m)");
  metrics
      ->add_option("--ground", m->ground,
                   "Ground elevation of every building without "
                   "--base-field (m)")
      ->capture_default_str()
      ->check(finite_in(-1000, 10000, "m"));
  metrics->add_option("-o,--output", m->output, "CSV instead of stdout");
  metrics->add_flag("--json", m->json, "JSON on stdout");
  metrics->callback([m, &global] {
    apply_global_options(global);
    run_metrics(*m);
  });

  auto s = std::make_shared<StudyOptions>();
  CLI::App* study = cmd->add_subcommand(
      "study",
      "The paper's Section 4.4 simulation: a 10 m x 10 m, 10 m high building on a plane, "
      "observers\n"
      "uniformly random in a 100 m square around it over the 24 h of the nav file's day, every\n"
      "satellite of every constellation above --cutoff. Reports Table 3's shares (I_inf, I_8,\n"
      "I_1), eq. 6's logistic regression on log(1 + distance) and writes Fig. 15 and Fig. 16 as\n"
      "PNG (plus CSVs of their data) into --out-dir. Runs with no arguments on the bundled\n"
      "2016-06-06 multi-GNSS nav file.\n"
      "  umbra sampling study --n 1000000 --json");
  study->add_option("--nav", s->nav, "RINEX navigation file(s); default: the bundled BRDC 2016-158")
      ->default_str("data/gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx");
  study->add_option("--date", s->date,
                    "The day to simulate, YYYY-MM-DD (GPS time); default: the "
                    "nav files' day");
  study->add_option("--n", s->settings.observer_epochs, "Observer-epochs (random place and time)")
      ->capture_default_str();
  study->add_option("--height", s->settings.building_height_m, "Building height (m)")
      ->capture_default_str()
      ->check(finite_in(0.1, 1000, "m"));
  study->add_option("--side", s->settings.building_side_m, "Building side (m)")
      ->capture_default_str()
      ->check(finite_in(0.1, 10000, "m"));
  study->add_option("--area", s->settings.area_side_m, "Side of the observation square (m)")
      ->capture_default_str()
      ->check(finite_in(1, 100000, "m"));
  study
      ->add_option("--curve-heights", s->settings.curve_heights_m,
                   "Building heights of the probability curves (Fig. 16)")
      ->capture_default_str()
      ->check(finite_in(0.1, 1000, "m"));
  study
      ->add_option("--antenna-height", s->settings.antenna_height_m,
                   "Receiver height above the plane (m)")
      ->capture_default_str()
      ->check(finite_in(0, 100, "m"));
  study->add_option("--cutoff", s->settings.cutoff_deg, "Elevation cut-off (deg)")
      ->capture_default_str()
      ->check(finite_in(0, 89.9, "deg"));
  study->add_option("--bin", s->settings.distance_bin_m, "Distance bin of the curves (m)")
      ->capture_default_str()
      ->check(finite_in(0.01, 1000, "m"));
  study->add_option("--site", s->site, "Where the building stands, X,Y in --site-crs")
      ->capture_default_str();
  study->add_option("--site-crs", s->site_crs, "CRS of --site")->capture_default_str();
  study->add_option("--seed", s->settings.seed, "Random seed")->capture_default_str();
  study->add_option("--out-dir", s->out_dir, "Folder for the figures and their CSVs")
      ->capture_default_str();
  study->add_flag("--json", s->json, "JSON report on stdout");
  study->callback([s, &global] {
    apply_global_options(global);
    run_study(*s);
  });
}

}  // namespace umbra::cli
