// umbra obs: GNSS observation files -> the observation table (CSV), or a summary of them.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/orbit_loading.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/gsdc.hpp"
#include "gnss/observation_binary.hpp"
#include "gnss/observations.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/smartloc.hpp"
#include "gnss/sp3.hpp"
#include "gnss/trajectory.hpp"

namespace umbra::cli {
namespace {

struct ObsOptions {
  std::vector<std::string> inputs;
  std::vector<std::string> nav;
  std::string sp3;
  std::string receiver;
  std::string truth;
  std::string crs;
  double cutoff = 5.0;
  std::string output;
  bool summary = false;
};

gnss::Vec3 parse_receiver(const std::string& text) {
  std::stringstream s(text);
  gnss::Vec3 p;
  char c1 = 0, c2 = 0;
  if (!(s >> p.x() >> c1 >> p.y() >> c2 >> p.z()) || c1 != ',' || c2 != ',' || !s.eof())
    fail("--receiver '{}': expected X,Y,Z in ECEF metres", text);
  if (p.norm() < 6.0e6 || p.norm() > 6.5e6)
    fail(
        "--receiver '{}' is {:.0f} km from the Earth's centre, not on its surface (ECEF metres "
        "expected)",
        text, p.norm() / 1e3);
  return p;
}

void print_summary(const std::string& input, const gnss::ObservationStats& s) {
  const gnss::Calendar first = gnss::calendar_from_gps(s.first);
  std::cout << fmt::format(
      "{}\n  epochs: {} from {:04d}-{:02d}-{:02d} {:02d}:{:02d}:{:04.1f} GPST (week {}, tow "
      "{:.1f}), span {:.1f} s\n",
      input, s.epochs, first.year, first.month, first.day, first.hour, first.minute, first.second,
      gnss::gps_week(s.first), gnss::time_of_week(s.first), s.last - s.first);
  std::map<gnss::System, int> satellites;
  for (const auto& [sat, rows] : s.rows_per_satellite) ++satellites[sat.system];
  std::cout << fmt::format("  {:<8} {:>5} {:>9} {:>9} {:>8} {:>14}\n", "system", "sats", "received",
                           "missing", "missing%", "C/N0 mean/min/max");
  for (const auto& [system, count] : satellites) {
    const std::uint64_t rx = s.received.count(system) ? s.received.at(system) : 0;
    const std::uint64_t miss = s.missing.count(system) ? s.missing.at(system) : 0;
    const std::uint64_t no_cn0 =
        s.received_without_cn0.count(system) ? s.received_without_cn0.at(system) : 0;
    const std::string cn0 =
        rx > no_cn0 ? fmt::format("{:.1f} / {:.1f} / {:.1f}",
                                  s.cn0_sum.at(system) / static_cast<double>(rx - no_cn0),
                                  s.cn0_min.at(system), s.cn0_max.at(system))
                    : "-";
    std::cout << fmt::format("  {:<8} {:>5} {:>9} {:>9} {:>7.1f}% {:>14}\n",
                             gnss::system_name(system), count, rx, miss,
                             100.0 * static_cast<double>(miss) /
                                 static_cast<double>(std::max<std::uint64_t>(1, rx + miss)),
                             cn0);
  }
  if (s.epochs_without_position > 0)
    std::cout << fmt::format("  {} epochs outside the --truth trajectory were skipped\n",
                             s.epochs_without_position);
  if (s.rows_skipped > 0)
    std::cout << fmt::format(
        "  {} rows skipped as damaged (extra or missing fields), the first at line {}\n",
        s.rows_skipped, s.first_skipped_line);
  if (s.no_orbit > 0)
    std::cout << fmt::format("  {} received signals have no orbit in the navigation data\n",
                             s.no_orbit);
  for (const std::string& system : s.systems_without_cn0)
    std::cout << fmt::format(
        "  {}: the file records no C/N0 (S observable): its rows are received=1 with an empty "
        "cn0_dbhz\n",
        system);
}

void run_obs(const ObsOptions& o) {
  if (o.inputs.empty()) fail("obs: give at least one observation file");
  if (!o.summary && o.output.empty() && o.inputs.size() > 1)
    log::info("obs: {} inputs, one table on stdout", o.inputs.size());
  if (!(o.cutoff >= -5.0 && o.cutoff < 90.0))
    fail("--cutoff {} is not an elevation in degrees", o.cutoff);
  gnss::ObservationOptions options;
  options.cutoff_deg = o.cutoff;
  // "wls": the receiver positions a GSDC device_gnss.csv carries (its default anyway).
  if (!o.receiver.empty() && o.receiver != "wls") options.receiver = parse_receiver(o.receiver);
  if (o.receiver == "wls")
    for (const auto& input : o.inputs)
      if (!gnss::is_gsdc_device_gnss(input))
        fail("--receiver wls: {} is not a GSDC device_gnss.csv (the only input with WLS fixes)",
             input);
  std::optional<gnss::Trajectory> truth;
  if (!o.truth.empty()) {
    truth = gnss::Trajectory::read_csv(o.truth);
    options.trajectory = &*truth;
  }
  // --crs: receiver columns in a map CRS (ECEF by default), read back by every table reader.
  std::optional<gnss::EcefToDsm> to_crs;
  if (!o.crs.empty() && o.output.ends_with(".bin"))
    fail("--crs: the binary table keeps receivers in ECEF; write CSV for a map CRS");
  if (!o.crs.empty()) to_crs.emplace(o.crs, "--crs");
  for (const std::string& input : o.inputs)
    if (!std::filesystem::exists(input)) fail("{}: no such file", input);
  {
    std::vector<NamedPath> inputs{{"--sp3", o.sp3}, {"--truth", o.truth}};
    for (const auto& input : o.inputs) inputs.push_back({"INPUT", input});
    for (const auto& nav : o.nav) inputs.push_back({"--nav", nav});
    const NamedPath outputs[] = {{"-o", o.output}};
    check_outputs_distinct(inputs, outputs);
  }
  const auto orbits = load_orbits(o.nav, o.sp3, "obs");

  std::optional<OutputFile> file;
  std::ofstream out_file;
  if (!o.summary && !o.output.empty() && o.output != "-") {
    file.emplace(o.output, OutputMedium::text);
    out_file.open(file->temp_path(), std::ios::binary);
    if (!out_file) fail("{}: cannot write", o.output);
  }
  std::ostream& out = file ? static_cast<std::ostream&>(out_file) : std::cout;
  // The header goes out with the first row, so that an input refused before any row leaves
  // stdout empty.
  // -o NAME.bin: the compact binary form.
  const bool binary = o.output.size() > 4 && o.output.ends_with(".bin");
  bool header_written = false;
  std::optional<gnss::ObservationBinaryWriter> binary_writer;
  const auto header_once = [&] {
    if (!header_written) {
      if (binary)
        binary_writer.emplace(out);
      else
        gnss::write_observation_csv_header(out, o.crs);
    }
    header_written = true;
  };
  const auto write_one = [&](const gnss::Observation& obs) {
    if (binary)
      binary_writer->write(obs);
    else
      gnss::write_observation_csv_row(out, obs);
  };
  std::uint64_t total_rows = 0;
  for (const std::string& input : o.inputs) {
    const auto write_row = [&](const gnss::Observation& obs) {
      if (o.summary) return;
      header_once();
      if (!to_crs) return write_one(obs);
      gnss::Observation moved = obs;
      moved.receiver = to_crs->from_ecef(obs.receiver);
      if (!moved.receiver.allFinite()) fail("--crs: a receiver cannot be transformed");
      write_one(moved);
    };
    const auto stats = gnss::is_gnsslogger_log(input)
                           ? gnss::observations_from_gnsslogger(input, *orbits, options, write_row)
                       : gnss::is_gsdc_device_gnss(input)
                           ? gnss::observations_from_gsdc(input, *orbits, options, write_row)
                       : gnss::is_smartloc_raw(input)
                           ? gnss::observations_from_smartloc(input, *orbits, options, write_row)
                           : gnss::observations_from_rinex(input, *orbits, options, write_row);
    if (o.summary) print_summary(input, stats);
    if (stats.rows_skipped > 0)
      log::warn("{}: {} damaged rows skipped (extra or missing fields), the first at line {}",
                input, stats.rows_skipped, stats.first_skipped_line);
    if (stats.no_orbit > 0)
      log::warn("{}: {} received signals dropped: no orbit covers them at their epoch", input,
                stats.no_orbit);
    if (!o.summary && !stats.systems_without_cn0.empty())
      log::warn("{}: no C/N0 recorded for {}: rows are kept with an empty cn0_dbhz (received=1)",
                input, fmt::join(stats.systems_without_cn0, ", "));
    std::uint64_t rows = 0;
    for (const auto& [system, n] : stats.received) rows += n;
    for (const auto& [system, n] : stats.missing) rows += n;
    total_rows += rows;
  }
  if (!o.summary && total_rows == 0)
    fail("obs: no observation rows from {} (no satellite above --cutoff {} with an orbit)",
         fmt::join(o.inputs, ", "), o.cutoff);
  if (!o.summary) header_once();
  if (binary_writer) binary_writer->finish();
  if (file) {
    out_file.close();
    if (!out_file) fail("{}: write failed", o.output);
    file->commit();
    log::info("wrote {}", o.output);
  }
}

}  // namespace

void add_obs_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<ObsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "obs",
      "GNSS observations -> the observation table: one row per epoch and satellite with the\n"
      "satellite's azimuth/elevation from the orbits and the C/N0, and an empty C/N0 for a\n"
      "satellite above --cutoff that the epoch did not receive.\n"
      "  umbra obs rover.obs --nav brdc1580.16n -o obs.csv\n"
      "  umbra obs rover.obs --nav brdc1580.16n --summary");
  cmd->add_option("inputs", o->inputs,
                  "RINEX observation files (2.10, 2.11, 3.0x), Android GnssLogger logs (v1.4, "
                  "v2.0.x, v3.0.x), GSDC 2022/2023 device_gnss.csv tables or smartLoc raw u-blox "
                  "exports (receiver at their ground truth)")
      ->required();
  cmd->add_option("--nav", o->nav, "RINEX navigation files (2.x GPS/GLONASS, 3.0x mixed)");
  cmd->add_option("--sp3", o->sp3,
                  "SP3-c/d precise orbits (with --nav: broadcast orbits where the SP3 has no "
                  "epochs around the time; without: such signals are dropped and counted)");
  cmd->add_option("--receiver", o->receiver,
                  "Receiver position X,Y,Z in ECEF metres, or wls for a GSDC device_gnss.csv's "
                  "own fixes (default: the RINEX header's APPROX POSITION, a GnssLogger log's "
                  "nearest Fix, a device_gnss.csv's WLS position, a smartLoc export's ground "
                  "truth)");
  cmd->add_option("--truth", o->truth,
                  "Receiver trajectory CSV (tow_s [gps_week] with x,y,z ECEF m or lat_deg,"
                  "lon_deg,height_m), interpolated per epoch; epochs outside it are skipped");
  cmd->add_option(
      "--crs", o->crs,
      "Receivers as rx_e,rx_n,rx_h (easting, northing, ellipsoidal height) in this CRS, "
      "e.g. EPSG:25833, under a '# receiver_crs=' first line (default: rx_x,rx_y,rx_z "
      "in ECEF metres); every umbra command reads both");
  cmd->add_option("--cutoff", o->cutoff, "Elevation cut-off for missing rows, degrees")
      ->capture_default_str()
      ->check(finite_in(-5, 89.9, "deg"));
  cmd->add_option("-o,--output", o->output,
                  "CSV (gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z; default stdout); "
                  "a name ending in .bin writes the compact binary form (docs/gnss.md)");
  cmd->add_flag("--summary", o->summary,
                "Print epochs, span, systems, satellites, C/N0 per system and the missing share");
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_obs(*o);
  });
}

}  // namespace umbra::cli
