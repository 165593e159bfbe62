#include "gnss/observations.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "core/error.hpp"
#include "gnss/rinex_obs.hpp"

namespace umbra::gnss {

ObservationStats observations_from_rinex(const std::filesystem::path& rinex,
                                         const OrbitSource& orbits,
                                         const ObservationOptions& options,
                                         const std::function<void(const Observation&)>& sink) {
  RinexObsReader reader(rinex);
  const ObsHeader& header = reader.header();
  const std::optional<Vec3> receiver = options.receiver ? options.receiver : header.approx_position;
  if (!receiver)
    fail(
        "{}: the header has no APPROX POSITION XYZ; give the receiver with --receiver X,Y,Z "
        "(ECEF metres)",
        rinex.string());
  ObservationStats stats;
  // The C/N0 observable of each system the file records.
  std::map<System, int> cn0_index;
  for (const auto& [system, types] : header.types) {
    const std::string t = reader.cn0_type(system);
    if (!t.empty())
      cn0_index[system] = reader.type_index(system, t);
    else if (header.version >= 3.0 || system == System::gps)
      stats.systems_without_cn0.push_back(std::string(system_name(system)));
  }
  // Satellites that can be missing: those of systems the receiver records.
  std::vector<SatId> candidates;
  for (const SatId& sat : orbits.satellites()) {
    const bool tracked = header.version >= 3.0  ? header.types.count(sat.system) > 0
                         : header.system == 'M' ? true
                                                : static_cast<char>(sat.system) == header.system;
    if (tracked && cn0_index.count(sat.system)) candidates.push_back(sat);
  }

  ObsEpoch epoch;
  std::set<SatId> received;
  while (reader.next(epoch)) {
    if (stats.epochs == 0) stats.first = epoch.time;
    stats.last = epoch.time;
    ++stats.epochs;
    received.clear();
    for (const SatObservation& s : epoch.sats) {
      auto index = cn0_index.find(s.sat.system);
      if (index == cn0_index.end()) continue;  // no C/N0 recorded for this system
      const auto p = position_seen_from(orbits, s.sat, epoch.time, *receiver);
      if (!p) {
        ++stats.no_orbit;
        continue;
      }
      received.insert(s.sat);
      const AzEl ae = azimuth_elevation(*receiver, *p);
      const double cn0 = s.values[static_cast<std::size_t>(index->second)];
      Observation o{epoch.time, s.sat, ae.az_deg, ae.el_deg, cn0 > 0 ? cn0 : NAN, *receiver};
      sink(o);
      if (o.missing()) {
        ++stats.missing[s.sat.system];
      } else {
        ++stats.received[s.sat.system];
        auto [it, fresh] = stats.cn0_min.try_emplace(s.sat.system, cn0);
        if (!fresh) it->second = std::min(it->second, cn0);
        auto [jt, fresh_max] = stats.cn0_max.try_emplace(s.sat.system, cn0);
        if (!fresh_max) jt->second = std::max(jt->second, cn0);
        stats.cn0_sum[s.sat.system] += cn0;
      }
      ++stats.rows_per_satellite[s.sat];
    }
    for (const SatId& sat : candidates) {
      if (received.count(sat)) continue;
      const auto p = position_seen_from(orbits, sat, epoch.time, *receiver);
      if (!p) continue;
      const AzEl ae = azimuth_elevation(*receiver, *p);
      if (ae.el_deg < options.cutoff_deg) continue;
      sink({epoch.time, sat, ae.az_deg, ae.el_deg, NAN, *receiver});
      ++stats.missing[sat.system];
      ++stats.rows_per_satellite[sat];
    }
  }
  if (stats.epochs == 0) fail("{}: no observation epochs after the header", rinex.string());
  return stats;
}

void write_observation_csv_header(std::ostream& out) {
  out << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z\n";
}

void write_observation_csv_row(std::ostream& out, const Observation& o) {
  out << fmt::format("{},{:.3f},{},{:.4f},{:.4f},{},{:.3f},{:.3f},{:.3f}\n", gps_week(o.time),
                     time_of_week(o.time), o.sat.str(), o.az_deg, o.el_deg,
                     o.missing() ? std::string() : fmt::format("{:.2f}", o.cn0_dbhz),
                     o.receiver.x(), o.receiver.y(), o.receiver.z());
}

}  // namespace umbra::gnss
