#include "gnss/observations.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <set>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "gnss/epoch_emitter.hpp"
#include "gnss/gnsslogger.hpp"
#include "gnss/rinex_obs.hpp"

namespace umbra::gnss {

ObservationStats observations_from_rinex(const std::filesystem::path& rinex,
                                         const OrbitSource& orbits,
                                         const ObservationOptions& options,
                                         const std::function<void(const Observation&)>& sink) {
  RinexObsReader reader(rinex);
  const ObsHeader& header = reader.header();
  if (!options.receiver && !header.approx_position && options.trajectory == nullptr)
    fail(
        "{}: the header has no APPROX POSITION XYZ; give the receiver with --receiver X,Y,Z "
        "(ECEF metres) or a trajectory with --truth",
        rinex.string());
  ObservationStats stats;
  const std::map<System, int> cn0_index = reader.cn0_columns();
  std::set<System> tracked;
  for (const auto& [system, column] : cn0_index) {
    // Without a C/N0 observable the epochs still say which satellites were received.
    if (column < 0) stats.systems_without_cn0.push_back(std::string(system_name(system)));
    tracked.insert(system);
  }
  EpochEmitter emitter(orbits, options, sink, stats);
  emitter.track(tracked);
  ObsEpoch epoch;
  std::vector<std::pair<SatId, double>> signals;
  while (reader.next(epoch)) {
    signals = RinexObsReader::signals_of(epoch, cn0_index);
    emitter.epoch(epoch.time,
                  emitter.receiver_at(epoch.time, [&] { return header.approx_position; }), signals);
  }
  if (stats.epochs == 0)
    fail("{}: no observation epochs{}", rinex.string(),
         stats.epochs_without_position ? " inside the --truth trajectory" : " after the header");
  require_orbit_coverage(rinex, stats);
  return stats;
}

ObservationStats observations_from_gnsslogger(const std::filesystem::path& path,
                                              const OrbitSource& orbits,
                                              const ObservationOptions& options,
                                              const std::function<void(const Observation&)>& sink) {
  const GnssLoggerLog log = read_gnsslogger(path);
  if (log.raw.empty()) fail("{}: no Raw measurement with a GPS time", path.string());
  // Receiver positions: the phone's own fixes (GPS provider first), each at its GPS time.
  std::vector<std::pair<GpsSeconds, Vec3>> fixes;
  for (int pass = 0; pass < 2 && fixes.empty(); ++pass)
    for (const GnssLoggerFix& f : log.fixes) {
      const bool gps = f.provider == "gps" || f.provider == "GPS";
      if (pass == 0 && !gps) continue;
      const GpsSeconds t = static_cast<double>(f.unix_ms) * 1e-3 - 315964800.0 +
                           leap_seconds_at_utc(calendar_from_gps(
                               static_cast<double>(f.unix_ms) * 1e-3 - 315964800.0));
      fixes.emplace_back(t, ecef_from_geodetic({f.lat_deg, f.lon_deg, f.altitude_m}));
    }
  std::sort(fixes.begin(), fixes.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  const auto nearest_fix = [&](GpsSeconds t, int line) -> std::optional<Vec3> {
    const auto it = std::lower_bound(fixes.begin(), fixes.end(), t,
                                     [](const auto& f, GpsSeconds v) { return f.first < v; });
    const std::pair<GpsSeconds, Vec3>* best = nullptr;
    if (it != fixes.end()) best = &*it;
    if (it != fixes.begin() && (best == nullptr || t - std::prev(it)->first < best->first - t))
      best = &*std::prev(it);
    if (best == nullptr || std::fabs(best->first - t) > 10.0)
      fail(
          "{}:{}: no Fix row within 10 s of this epoch; give the receiver with --receiver "
          "X,Y,Z (ECEF metres)",
          path.string(), line);
    return best->second;
  };
  ObservationStats stats;
  // The truncated last line comes after every other line.
  stats.rows_skipped =
      static_cast<std::uint64_t>(log.unreadable_rows) + (log.truncated_last_line > 0 ? 1 : 0);
  stats.first_skipped_line =
      log.unreadable_rows > 0 ? log.first_unreadable_line : log.truncated_last_line;
  std::set<System> tracked;
  for (const GnssLoggerRaw& r : log.raw)
    if (r.sat) tracked.insert(r.sat->system);
  EpochEmitter emitter(orbits, options, sink, stats);
  emitter.track(tracked);
  for_each_gnsslogger_epoch(log, [&](GpsSeconds t, int line, const auto& signals) {
    emitter.epoch(t, emitter.receiver_at(t, [&] { return nearest_fix(t, line); }), signals);
  });
  require_orbit_coverage(path, stats);
  return stats;
}

void for_each_gnsslogger_epoch(
    const GnssLoggerLog& log,
    const std::function<void(GpsSeconds, int, const std::vector<std::pair<SatId, double>>&)>& f) {
  std::vector<std::pair<SatId, double>> signals;
  for (std::size_t i = 0; i < log.raw.size();) {
    const std::int64_t epoch = log.raw[i].time_nanos;
    const GpsSeconds t = log.raw[i].gps_time();
    const int line = log.raw[i].line;
    signals.clear();
    for (; i < log.raw.size() && log.raw[i].time_nanos == epoch; ++i) {
      const GnssLoggerRaw& r = log.raw[i];
      if (r.sat && l1_band(r.carrier_hz)) signals.emplace_back(*r.sat, r.cn0_dbhz);
    }
    f(t, line, signals);
  }
}

bool is_gnsslogger_log(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  // Its comment header comes first; a RINEX file's first line is its version line.
  for (int i = 0;
       i < 1000 && getline_capped(in, line, path.string(), i + 1) && line.rfind("#", 0) == 0; ++i)
    if (line.rfind("# Raw,", 0) == 0 || line.rfind("# Version", 0) == 0) return true;
  return false;
}

void write_observation_csv_header(std::ostream& out, const std::string& receiver_crs) {
  if (receiver_crs.empty()) {
    out << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z,received\n";
    return;
  }
  out << kReceiverCrsComment << receiver_crs << "\n"
      << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_e,rx_n,rx_h,received\n";
}

void write_observation_csv_row(std::ostream& out, const Observation& o) {
  out << fmt::format("{},{:.3f},{},{:.4f},{:.4f},{},{:.3f},{:.3f},{:.3f},{}\n", gps_week(o.time),
                     time_of_week(o.time), o.sat.str(), o.az_deg, o.el_deg,
                     o.has_cn0() ? fmt::format("{:.2f}", o.cn0_dbhz) : std::string(),
                     o.receiver.x(), o.receiver.y(), o.receiver.z(), o.received ? 1 : 0);
}

}  // namespace umbra::gnss
