#include "positioning/context_logs.hpp"

#include <fstream>
#include <map>
#include <set>
#include <string>

#include "core/error.hpp"
#include "gnss/epoch_emitter.hpp"
#include "gnss/gnsslogger.hpp"
#include "gnss/rinex_obs.hpp"

namespace umbra::positioning {
namespace {

bool is_rinex_observation_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  return first.find("RINEX VERSION / TYPE") != std::string::npos && first.size() > 20 &&
         first[20] == 'O';
}

gnss::Observation received(gnss::GpsSeconds t, const gnss::SatId& sat, double cn0) {
  gnss::Observation o;
  o.time = t;
  o.sat = sat;
  o.cn0_dbhz = cn0 > 0 ? cn0 : NAN;
  o.received = true;
  return o;
}

std::vector<gnss::Observation> gnsslogger_signals(const std::filesystem::path& path) {
  const gnss::GnssLoggerLog log = gnss::read_gnsslogger(path);
  if (log.raw.empty()) fail("{}: no Raw measurement with a GPS time", path.string());
  std::vector<gnss::Observation> rows;
  std::set<gnss::SatId> seen;
  for (std::size_t i = 0; i < log.raw.size();) {
    const std::int64_t epoch = log.raw[i].time_nanos;
    const gnss::GpsSeconds t = log.raw[i].gps_time();
    seen.clear();
    for (; i < log.raw.size() && log.raw[i].time_nanos == epoch; ++i) {
      const gnss::GnssLoggerRaw& r = log.raw[i];
      if (r.sat && gnss::l1_band(r.carrier_hz) && seen.insert(*r.sat).second)
        rows.push_back(received(t, *r.sat, r.cn0_dbhz));
    }
  }
  return rows;
}

std::vector<gnss::Observation> rinex_signals(const std::filesystem::path& path) {
  gnss::RinexObsReader reader(path);
  std::map<gnss::System, int> cn0_index;
  for (const auto& [system, types] : reader.header().types) {
    const std::string t = reader.cn0_type(system);
    if (!t.empty()) cn0_index[system] = reader.type_index(system, t);
  }
  if (cn0_index.empty())
    fail("{}: no C/N0 observable (S1*) for any system: context detection needs signal strength",
         path.string());
  std::vector<gnss::Observation> rows;
  gnss::ObsEpoch epoch;
  while (reader.next(epoch))
    for (const gnss::SatObservation& s : epoch.sats) {
      const auto index = cn0_index.find(s.sat.system);
      if (index != cn0_index.end())
        rows.push_back(
            received(epoch.time, s.sat, s.values[static_cast<std::size_t>(index->second)]));
    }
  if (rows.empty()) fail("{}: no observation epochs after the header", path.string());
  return rows;
}

}  // namespace

std::optional<std::vector<gnss::Observation>> received_signals_of_log(
    const std::filesystem::path& path) {
  if (gnss::is_gnsslogger_log(path)) return gnsslogger_signals(path);
  if (is_rinex_observation_file(path)) return rinex_signals(path);
  return std::nullopt;
}

}  // namespace umbra::positioning
